#!/usr/bin/env bash
# Lever 4's full chain, fold K (1 or 2; fold 0 is run.sh): the fold-K levelled refiner at 1,200 steps, scored on
# fold K with the fold-K prior and its leave-one-fold-out curves, against the 600-step chain's fold-K answers.
#   sweeps/results/refiner_long/fold.sh 1
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
K=$1; D=outputs/refiner_long/fold$K; E=outputs/refiner_long/eval; mkdir -p $E
[ -f $D/checkpoints/last.ckpt ] || python train.py experiment=real_lite0_fine_hr trainer.max_steps=1200 \
  data.source.cv_folds=3 data.source.cv_fold=$K init_weights=outputs/lite0_eval/fold$K.pt hydra.run.dir=$D > $D.log 2>&1
[ -f $E/ref_fold$K.pt ] || upright ship-weights $D/checkpoints/last.ckpt --out $E/ref_fold$K.pt
echo trained $K $(date -u +%T)
[ -f $E/fold$K.jsonl ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:$K/3 --seeds 1 \
  --ckpt outputs/lite0_ref/eval/prior_lofo$K.pt --refiner $E/ref_fold$K.pt --rows network:e8r1,default \
  --per-sample $E/fold$K.jsonl --json $E/fold$K.json > $E/fold$K.log 2>&1
python sweeps/results/levelling/lever2_rule.py $E/fold$K.jsonl sweeps/results/levelling/fold${K}_levelled.jsonl | tee $E/rule_fold$K.txt
echo scored $K $(date -u +%T)
