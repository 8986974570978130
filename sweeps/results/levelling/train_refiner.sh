#!/usr/bin/env bash
# Issue 28 lever: the fold-K refiner (real_lite0_fine_hr recipe, 600 steps, seed 102) trained on levelled files.
cd /work/main
K=${1:-0}
if [ "$K" = all ]; then INIT=upright/weights/real_lite0.pt; FOLD=""; else INIT=outputs/lite0_eval/fold$K.pt; FOLD="data.source.cv_folds=3 data.source.cv_fold=$K"; fi
D=outputs/level_ref/fold$K
[ -f $D/checkpoints/last.ckpt ] || .venv/bin/python train.py experiment=real_lite0_fine_hr $FOLD init_weights=$INIT \
  data.source.levels=/work/main/conf/data/levels/real_trainable.json hydra.run.dir=$D > $D.log 2>&1
E=outputs/level_ref/eval; mkdir -p $E
[ -f $E/ref_fold$K.pt ] || .venv/bin/upright ship-weights $D/checkpoints/last.ckpt --out $E/ref_fold$K.pt
echo trained $K $(date -u +%T)
