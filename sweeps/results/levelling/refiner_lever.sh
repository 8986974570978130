#!/usr/bin/env bash
# A refiner lever of issue 28 on fold K: the levelled fold-K refiner of the shipped recipe (experiment=real_lite0_fine_hr,
# from the fold-K prior) with the lever's overrides, scored on fold K with the fold-K prior and its leave-one-fold-out
# curves, against the shipped chain's fold-K answers (fold${K}_levelled.jsonl here), by lever 2's rule.
#   sweeps/results/levelling/refiner_lever.sh OUT K [key=value ...]
#   sweeps/results/levelling/refiner_lever.sh outputs/refiner_long 1 trainer.max_steps=1200
# Writes OUT/foldK (the run), OUT/eval/ref_foldK.pt, OUT/eval/foldK.json(l) and OUT/eval/rule_foldK.txt.
# BASELINE=FILE.jsonl compares against other fold-K answers of the shipped chain (e.g. ones rebuilt on this CPU).
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
OUT=$1; K=$2; shift 2
D=$OUT/fold$K; E=$OUT/eval; mkdir -p "$E"
BASELINE=${BASELINE:-sweeps/results/levelling/fold${K}_levelled.jsonl}
[ -f "$E/ref_fold$K.pt" ] || [ ! -d "$D" ] || rm -rf "$D"  # an unfinished run starts again (seeded)
[ -f "$E/ref_fold$K.pt" ] || python train.py experiment=real_lite0_fine_hr "$@" data.source.cv_folds=3 \
  data.source.cv_fold="$K" init_weights=outputs/lite0_eval/fold"$K".pt hydra.run.dir="$D" > "$D.log" 2>&1
[ -f "$E/ref_fold$K.pt" ] || upright ship-weights "$D/checkpoints/last.ckpt" --out "$E/ref_fold$K.pt"
echo trained "$K" "$(date -u +%T)"
[ -f "$E/fold$K.jsonl" ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:"$K"/3 \
  --seeds 1 --ckpt outputs/lite0_ref/eval/prior_lofo"$K".pt --refiner "$E/ref_fold$K.pt" --rows network:e8r1,default \
  --per-sample "$E/fold$K.jsonl" --json "$E/fold$K.json" > "$E/fold$K.log" 2>&1
python sweeps/results/levelling/lever2_rule.py "$E/fold$K.jsonl" "$BASELINE" \
  | tee "$E/rule_fold$K.txt"
echo scored "$K" "$(date -u +%T)"
