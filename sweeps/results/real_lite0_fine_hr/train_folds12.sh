#!/usr/bin/env bash
# Issue 28: fold refiners 1 and 2 (600 steps, as fold 0), then each scored on its fold (network:e8r1, default).
cd /work/main
for K in 1 2; do
  STEPS=600 bash outputs/lite0_ref/run.sh $K
  E=outputs/lite0_ref/eval; mkdir -p $E
  R=$E/ref_fold$K.pt
  [ -f $R ] || .venv/bin/upright ship-weights outputs/lite0_ref/fold$K/checkpoints/last.ckpt --out $R
done
echo trained-all
