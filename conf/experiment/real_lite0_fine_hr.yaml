# @package _global_
# A refinement network on ImageNet features: the real_lite0 prior fine-tuned on nearly upright panoramas (±15°,
# the residual tilts a refinement step sees) at 256×512 (a pixel 0.7°), its flatten angle head reading the
# stride-32 map area-averaged to the 4×8 grid it was trained on (model.network.angle_grid), so every weight
# carries over. 600 steps of batch 8 on every trainable real panorama, about 25 minutes on 2 CPU cores. Since
# 2026-12-21 on levelled files (data.source.levels: each file the levels file lists is rotated by the residual tilt
# the line method reads in it, so the near-upright labels this network learns are not the cameras' own 1–2° of
# error; chosen on fold 0, sweeps/results/levelling/). data.source.levels=null trains on the files as they are.
#   python train.py experiment=real_lite0_fine_hr [init_weights=PATH/real_lite0.pt]
#   python train.py experiment=real_lite0_fine_hr data.source.cv_folds=3 data.source.cv_fold=0 init_weights=PATH/fold0.pt
defaults:
  - real_lite0
  - override /tilts: r15
init_weights: ${paths.root_dir}/outputs/reproduce/real_lite0.pt   # where `upright reproduce-weights outputs/reproduce` writes it (it passes its own OUT)
data:
  source:
    levels: ${paths.root_dir}/conf/data/levels/real_trainable.json
  height: 256
  batch_size: 8
  eval_batch_size: 8
model:
  network:
    angle_grid: [4, 8]
  optimizer:
    lr: 3.0e-4
trainer:
  max_steps: 600
seed: 102
task_name: real_lite0_fine_hr
