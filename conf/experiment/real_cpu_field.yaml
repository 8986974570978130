# @package _global_
# experiment=real_cpu plus the dense up-field head (upright.models.heads.UpFieldHead, beyond the paper): the
# network also predicts, at every pixel of a stride-4 map, the up vector in that pixel's local frame
# (upright.geometry.up_field), trained by a solid-angle weighted L1 beside the chord loss; NetworkMethod reads
# the up vector from that field by default (readout=auto; readout=angle reads the angle head of the same net).
# The head makes a step ~1.5× slower on 2 CPU cores (1.0 s against 0.66 s), so the same wall clock as
# real_cpu (about 80 minutes) buys 4,800 steps instead of 7,200; the cosine schedule anneals over them.
#   python train.py experiment=real_cpu_field
defaults:
  - real_cpu
model:
  network:
    up_field: true
  loss:
    field_weight: 1.0
trainer:
  max_steps: 4800
task_name: real_cpu_field
