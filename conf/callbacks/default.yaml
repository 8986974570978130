# Checkpoints (last + best on validation), rich progress bar, learning-rate monitor.
model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: best
  monitor: ${monitor}
  mode: ${monitor_mode}
  save_last: true
  save_top_k: 1
  auto_insert_metric_name: false
progress_bar:
  _target_: lightning.pytorch.callbacks.RichProgressBar
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
elapsed_time:
  _target_: upright.callbacks.ElapsedTime
