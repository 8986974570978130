# @package _global_
# experiment=real_cpu_fine with the dense up-field head (upright.models.heads.UpFieldHead): the shipped network
# fine-tuned on nearly upright panoramas (tilts within ±15° per angle) with the field head beside its angle head
# (a head the initial weights lack starts fresh); NetworkMethod reads such a refiner at its field (readout=auto).
# 1,600 steps at ~0.94 s per step on 2 CPU cores (~25 minutes).
#   python train.py experiment=real_cpu_fine_field
defaults:
  - real_cpu_fine
model:
  network:
    up_field: true
  loss:
    field_weight: 1.0
trainer:
  max_steps: 1600
task_name: real_cpu_fine_field
