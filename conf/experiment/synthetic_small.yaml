# @package _global_
# The default CPU job (python train.py): small preset, synthetic panoramas. Spelled out as an experiment so
# that it can be combined with ablations: python train.py -m ablation=table6 experiment=synthetic_small
defaults:
  - override /data: synthetic
  - override /model: small
  - override /trainer: cpu
task_name: synthetic_small
