# @package _global_
# Implicit vs explicit alignment (Tables II, IV, V): one job each on SUN360.
defaults:
  - override /experiment: sun360_imp
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      alignment: imp,exp
group: alignment
tags: [alignment]
