#!/usr/bin/env bash
# Issue 28 lever: Lite0 trained to 2000 steps (resumed from the 1000-step run: steps 1000-2000 follow the second
# half of a 2000-step cosine), fold K of 3, then the out-of-fold rows of fold K.
cd /work/main
K=${1:-0}
D=outputs/lite0_2k/fold$K
if [ "$K" = all ]; then SRC=outputs/lite0_cv/all; FOLD=""; else SRC=outputs/lite0_cv/fold$K; FOLD="data.source.cv_folds=3 data.source.cv_fold=$K"; fi
[ -f $D/checkpoints/last.ckpt ] || .venv/bin/python train.py experiment=real_lite0 $FOLD trainer.max_steps=2000 \
  ckpt_path=$SRC/checkpoints/last.ckpt hydra.run.dir=$D > $D.log 2>&1
