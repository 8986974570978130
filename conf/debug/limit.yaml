# @package _global_
# A real but tiny run (loggers and checkpoints on): tiny preset, 2 epochs of 3 batches.
defaults:
  - override /trainer: cpu
  - override /data: synthetic
  - override /model: tiny
data:
  height: 64
  batch_size: 4
  eval_batch_size: 4
  train:
    length: 16
  val:
    length: 8
  test:
    length: 8
trainer:
  max_epochs: 2
  limit_train_batches: 3
  limit_val_batches: 2
  limit_test_batches: 2
