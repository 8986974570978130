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
  - cpu_recipe              # experiment/cpu_recipe.yaml: up-vector head, chord loss, AdamW, cosine to the end
  - override /data: real_mix
  - override /data/eval: synthetic
  - override /model: tiny
  - override /branches: full
  - override /task: joint
  - override /tilts: r90
  - override /loss: official
  - _self_
data:
  height: 64
  batch_size: 16
  eval_batch_size: 50
model:
  network:
    lut_output: column_rotation
trainer:
  max_steps: 2000
  check_val_every_n_epoch: 1
seed: 100
task_name: cpu_tables
tags: [cpu_tables]
