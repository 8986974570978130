_target_: lightning.Trainer
default_root_dir: ${paths.output_dir}
accelerator: cpu
devices: 1
precision: 32-true
max_epochs: 100
max_time: null          # e.g. "00:00:12:00" (dd:hh:mm:ss) bounds training by wall-clock time
check_val_every_n_epoch: 1
log_every_n_steps: 20
deterministic: false
gradient_clip_val: null
enable_model_summary: true
num_sanity_val_steps: 0
