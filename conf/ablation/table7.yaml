# @package _global_
# Table VII (M3D): only-angle, only-image, full.
defaults:
  - override /experiment: m3d_imp
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      task: angle,lut,joint
group: table7
tags: [table7]
