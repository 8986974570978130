# Checkpoints (best on validation; last = the latest weights, at every validation and at the end), rich
# progress bar, learning-rate monitor. (Lightning's save_last copies only on a new best: not used.)
model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best
  monitor: ${monitor}
  mode: ${monitor_mode}
  save_last: false
  save_top_k: 1
  auto_insert_metric_name: false
last_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  monitor: null
  save_top_k: 1
  save_on_train_epoch_end: false   # at validation end, like the best one (resumable)
  enable_version_counter: false
progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
elapsed_time:
  _target_: upright.callbacks.ElapsedTime
