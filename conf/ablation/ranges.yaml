# @package _global_
# Table III: training and test tilts in ±30°, ±60°, ±90° (every run also reports the ±30/±60/±90 subsets
# of its own test set as {split}/angle@±k/...).
defaults:
  - override /experiment: sun360_imp
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      tilts: r30,r60,r90
group: ranges
tags: [ranges]
