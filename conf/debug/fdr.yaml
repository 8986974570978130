# @package _global_
# Fast dev run: one train/val/test batch of every job on CPU, on the tiny preset and a small synthetic set,
# to check in seconds that a configuration (e.g. every row of a table) builds and runs end to end:
#   python train.py -m ablation=table6 debug=fdr
# debug/limit.yaml with fewer scenes and Lightning's fast_dev_run (which replaces limit's epoch and batch
# limits and disables loggers and checkpoints: use debug=limit to exercise those paths).
defaults:
  - limit
  - _self_
data:
  train:
    length: 8
  val:
    length: 4
  test:
    length: 4
trainer:
  fast_dev_run: true
  enable_model_summary: false
