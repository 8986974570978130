# @package _global_
# What the paper's four runs share (m3d_imp, m3d_exp, sun360_imp, sun360_exp add the dataset and the
# alignment): paper preset, 256×512, ±90° tilts, Adam 1e-4 (no scheduler), batch 6, seed 100, 100 epochs,
# one GPU, FP32, the released code's loss (loss=paper for the paper's Eqs. 12-16).
defaults:
  - override /model: paper
  - override /branches: full
  - override /task: joint
  - override /tilts: r90
  - override /loss: official
  - override /trainer: gpu
data:
  height: 256
  batch_size: 6
  eval_batch_size: 6
model:
  optimizer:
    lr: 1.0e-4
trainer:
  max_epochs: 100
seed: 100
