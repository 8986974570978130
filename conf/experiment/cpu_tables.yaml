# @package _global_
# The paper's ablation tables at CPU scale (README "The ablation tables at CPU scale"):
#   python train.py -m ablation=table6 experiment=cpu_tables      (six networks, about 40 min on 2 CPU cores)
#   python train.py -m ablation=table7 experiment=cpu_tables      (only-angle, only-image, full)
# The tiny preset at 64×128 with both heads, trained on the embedded synthetic scenes + every trainable real
# panorama (data=real_mix) for a fixed step budget and seed, over ±90° tilts; validated and tested on held-out
# synthetic scenes (200 / 1,000, seeded tilts), where the ground truth is exact and rows are told apart.
# Beyond the paper: the LUT head's output is a rotation per column frame (model.network.lut_output=
# column_rotation), which circular convolutions can produce; the paper's direct output must encode absolute
# longitude and learns slowly, and only with the ViT branch (full network: 16.3 vs 19.0 dB; docs/ablations.md).
defaults:
  - override /data: real_mix
  - override /data/eval: synthetic
  - override /model: tiny
  - override /branches: full
  - override /task: joint
  - override /tilts: r90
  - override /loss: official
  - override /trainer: cpu
data:
  height: 64
  batch_size: 16
  eval_batch_size: 50
model:
  network:
    angle_head: up
    angle_pool: flatten
    lut_output: column_rotation
  loss:
    angle_loss: chord
  optimizer:
    _target_: torch.optim.AdamW
    lr: 2.0e-3
    weight_decay: 0.05
  scheduler: null
trainer:
  max_epochs: -1
  max_steps: 2000
  check_val_every_n_epoch: 1
callbacks:
  cosine_to_end:
    _target_: upright.callbacks.CosineToEnd
    warmup: 0.03
    min_lr_ratio: 0.01
seed: 100
task_name: cpu_tables
tags: [cpu_tables]
