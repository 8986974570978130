# @package _global_
# The paper's SUN360 run with imp alignment (experiment/paper_run.yaml: paper preset, 256×512, ±90°, Adam 1e-4,
# batch 6, seed 100, 100 epochs). Put the upright panoramas under data/sun360/{train,val,test} (or data.source.root=...).
defaults:
  - paper_run
  - override /data: sun360
  - override /alignment: imp
  - _self_
task_name: sun360_imp
tags: [sun360, imp]
