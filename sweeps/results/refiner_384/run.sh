#!/usr/bin/env bash
# Lever 6 of issue 28 (README here): the fold-0 levelled refiner fine-tuned at 384x768 (the shipped recipe otherwise:
# 600 steps of batch 8, seed 102, from the fold-0 prior), scored on fold 0 as levers 2-5 were.
#   sweeps/results/refiner_384/run.sh        # about 60-70 minutes of training and 8 of scoring on 2 quiet cores
set -euo pipefail
cd "$(dirname "$0")/../../.."
export PATH=$PWD/.venv/bin:$PATH
D=outputs/refiner_384/fold0; E=outputs/refiner_384/eval; mkdir -p $E
[ -f $D/checkpoints/last.ckpt ] || python train.py experiment=real_lite0_fine_hr data.height=384 \
  data.source.cv_folds=3 data.source.cv_fold=0 init_weights=outputs/lite0_eval/fold0.pt hydra.run.dir=$D > $D.log 2>&1
[ -f $E/ref_fold0.pt ] || upright ship-weights $D/checkpoints/last.ckpt --out $E/ref_fold0.pt
echo trained $(date -u +%T)
[ -f $E/fold0.jsonl ] || upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 --seeds 1 \
  --ckpt outputs/lite0_ref/eval/prior_lofo0.pt --refiner $E/ref_fold0.pt --rows network:e8r1,default \
  --per-sample $E/fold0.jsonl --json $E/fold0.json > $E/fold0.log 2>&1
python sweeps/results/levelling/lever2_rule.py $E/fold0.jsonl | tee $E/rule.txt
echo scored $(date -u +%T)
