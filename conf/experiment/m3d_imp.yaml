# @package _global_
# The paper's M3D run with imp alignment: paper preset, 256×512, ±90° tilts, Adam 1e-4 (no scheduler),
# batch 6, seed 100, 100 epochs, one GPU, FP32. Put the upright panoramas under data/m3d/{train,val,test}
# (or data.source.root=...).
defaults:
  - override /data: m3d
  - override /model: paper
  - override /alignment: imp
  - override /branches: full
  - override /task: joint
  - override /tilts: r90
  - override /loss: official   # the released code's choice; loss=paper for the paper's Eqs. 12-16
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
task_name: m3d_imp
tags: [m3d, imp]
