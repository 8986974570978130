# Weights & Biases, offline by default (its files inside the run dir); one W&B run per job, grouped by table.
# Sync later with `wandb sync <run_dir>/wandb/offline-run-*`, or set logger.wandb.offline=false.
defaults:
  - csv
  - _self_
wandb:
  _target_: lightning.pytorch.loggers.WandbLogger
  project: upright
  group: ${group}
  tags: ${tags}
  save_dir: ${paths.output_dir}
  offline: true
  log_model: false
