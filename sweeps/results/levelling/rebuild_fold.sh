#!/usr/bin/env bash
# Rebuild fold K of the shipped chain's cross-validation on this machine (its CPU type rounds differently from
# the one the committed fold records came from, so levers are paired against a baseline rebuilt here):
# the fold-K prior (experiment=real_lite0 without fold K), the leave-one-fold-out curves, the levelled fold-K
# refiner of the shipped recipe, and fold K scored with records a hybrid can replay (`--prior-records`).
#   sweeps/results/levelling/rebuild_fold.sh K
# Writes outputs/lite0_eval/foldK.pt, outputs/lite0_ref/eval/prior_lofoK.*, outputs/level_ref_rebuilt/…
# Each stage is skipped when its output exists, so a stopped chain resumes.
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
K=$1
D=outputs/lite0_eval/fold${K}_run; PT=outputs/lite0_eval/fold$K.pt; mkdir -p outputs/lite0_eval outputs/lite0_ref/eval
if [ ! -f "$PT" ]; then
  rm -rf "$D"  # an unfinished run starts again (seeded)
  python train.py experiment=real_lite0 data.source.cv_folds=3 data.source.cv_fold="$K" hydra.run.dir="$D" > "$D.log" 2>&1
  upright ship-weights "$D/checkpoints/last.ckpt" --out "$PT"
fi
echo "prior $K $(date -u +%T)"
python sweeps/results/real_lite0_fine_hr/lofo_curves.py outputs/lite0_ref/eval
sweeps/results/levelling/refiner_lever.sh outputs/level_ref_rebuilt "$K"
