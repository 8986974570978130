# @package _global_
# The refinement network at twice the input size (256×512, a pixel 0.7° instead of 1.4°): the 128×256 refiner
# (experiment=real_cpu_fine) fine-tuned at 256×512, its flatten angle head reading the stride-32 map
# area-averaged to the 4×8 grid it was trained on (model.network.angle_grid), so every weight carries over.
# 40 minutes on 2 CPU cores (batch 16: about 1.5 s per step at this size, data included). Shipped as
# upright/weights/real_cpu_fine_hr.pt, the network of the shipped model's refinement step (see its MODEL_CARD.md).
#   python train.py experiment=real_cpu_fine_hr [init_weights=PATH/real_cpu_fine.pt]
defaults:
  - real_cpu_fine
init_weights: ${paths.root_dir}/outputs/reproduce/real_cpu_fine.pt   # where `upright reproduce-weights outputs/reproduce` writes it (it passes its own OUT)
data:
  height: 256
  batch_size: 16
  eval_batch_size: 16
model:
  network:
    angle_grid: [4, 8]
  optimizer:
    lr: 3.0e-4
trainer:
  max_steps: 1600
  check_val_every_n_epoch: 100   # validated once, at the end (the test on dev); no checkpoint is chosen on dev
seed: 102
task_name: real_cpu_fine_hr
