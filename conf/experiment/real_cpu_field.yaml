# @package _global_
# experiment=real_cpu plus the dense up-field head (upright.models.heads.UpFieldHead, beyond the paper): the
# network also predicts, at every pixel of a stride-4 map, the up vector in that pixel's local frame
# (upright.geometry.up_field), trained by a solid-angle weighted L1 beside the chord loss; NetworkMethod reads
# the up vector from that field by default (readout=auto; readout=angle reads the angle head of the same net).
#   python train.py experiment=real_cpu_field
defaults:
  - real_cpu
model:
  network:
    up_field: true
  loss:
    field_weight: 1.0
task_name: real_cpu_field
