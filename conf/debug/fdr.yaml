# @package _global_
# Fast dev run: one train/val/test batch of every job on CPU, on the tiny preset and a small synthetic set,
# to check in seconds that a configuration (e.g. every row of a table) builds and runs end to end:
#   python train.py -m ablation=table6 debug=fdr
# fast_dev_run disables loggers and checkpoints: use debug=limit to exercise those paths.
defaults:
  - override /trainer: cpu
  - override /data: synthetic
  - override /model: tiny
data:
  height: 64
  batch_size: 4
  eval_batch_size: 4
  train:
    length: 8
  val:
    length: 4
  test:
    length: 4
trainer:
  fast_dev_run: true
  enable_model_summary: false
