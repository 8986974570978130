# @package _global_
# The paper's M3D run with imp alignment (experiment/paper_run.yaml: paper preset, 256×512, ±90°, Adam 1e-4,
# batch 6, seed 100, 100 epochs). Put the upright panoramas under data/m3d/{train,val,test} (or data.source.root=...).
defaults:
  - paper_run
  - override /data: m3d
  - override /alignment: imp
  - _self_
task_name: m3d_imp
tags: [m3d, imp]
