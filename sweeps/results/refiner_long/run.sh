#!/usr/bin/env bash
# Lever 4 of issue 28 (README here): the fold-0 levelled refiner trained twice as long (1,200 steps instead of
# 600, otherwise the shipped real_lite0_fine_hr recipe, seed 102), then scored on fold 0 as lever 2 was.
#   sweeps/results/refiner_long/run.sh            # about 60 minutes of training and 5 of scoring on 2 quiet cores
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
D=outputs/refiner_long/fold0; E=outputs/refiner_long/eval; mkdir -p $E
[ -f $D/checkpoints/last.ckpt ] || python train.py experiment=real_lite0_fine_hr trainer.max_steps=1200 \
  data.source.cv_folds=3 data.source.cv_fold=0 init_weights=outputs/lite0_eval/fold0.pt hydra.run.dir=$D > $D.log 2>&1
[ -f $E/ref_fold0.pt ] || upright ship-weights $D/checkpoints/last.ckpt --out $E/ref_fold0.pt
echo trained $(date -u +%T)
[ -f $E/fold0.jsonl ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
  --ckpt outputs/lite0_ref/eval/prior_lofo0.pt --refiner $E/ref_fold0.pt --rows network:e8r1,default \
  --per-sample $E/fold0.jsonl --json $E/fold0.json > $E/fold0.log 2>&1
python sweeps/results/levelling/lever2_rule.py $E/fold0.jsonl | tee $E/rule.txt
echo scored $(date -u +%T)
