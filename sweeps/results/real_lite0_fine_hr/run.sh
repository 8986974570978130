#!/usr/bin/env bash
# Issue 28 lever: an ImageNet Lite0 refiner at 256x512 (the fold's 1k prior fine-tuned on ±15° tilts), fold K of 3.
cd /work/main
K=${1:-0}
if [ "$K" = all ]; then INIT=upright/weights/real_lite0.pt; FOLD=""; else INIT=outputs/lite0_eval/fold$K.pt; FOLD="data.source.cv_folds=3 data.source.cv_fold=$K"; fi
D=outputs/lite0_ref/fold$K
[ -f $D/checkpoints/last.ckpt ] || .venv/bin/python train.py experiment=real_lite0 $FOLD tilts=r15 init_weights=$INIT \
  data.height=256 data.batch_size=8 data.eval_batch_size=8 'model.network.angle_grid=[4,8]' model.optimizer.lr=3e-4 \
  trainer.max_steps=${STEPS:-1000} seed=102 task_name=real_lite0_fine_hr hydra.run.dir=$D > $D.log 2>&1
