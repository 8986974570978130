# @package _global_
# What the CPU recipes share (synthetic_cpu, real_cpu, cpu_tables and the experiments built on them, which
# override only what differs), as paper_run.yaml is for the paper's runs: the up-vector angle head (predict R·ẑ
# and convert; beyond the paper, it trains better than Euler angles) with a flattened pool (the tilt direction
# depends on absolute longitude), the chord loss on it, AdamW 2e-3, no epoch scheduler but a cosine decay over
# the step (or time) budget (callbacks.cosine_to_end), and the CPU trainer with no epoch limit.
defaults:
  - override /trainer: cpu
model:
  network:
    angle_head: up          # predict R·ẑ and convert (beyond the paper; trains better than Euler)
    angle_pool: flatten     # keep the spatial layout: the tilt direction depends on absolute longitude
  loss:
    angle_loss: chord       # ‖u_pred − u_gt‖ on the up vector
  optimizer:
    _target_: torch.optim.AdamW
    lr: 2.0e-3
    weight_decay: 0.05
  scheduler: null           # callbacks.cosine_to_end anneals over the step (or time) budget instead
trainer:
  max_epochs: -1
callbacks:
  cosine_to_end:            # cosine decay over max_steps (or over max_time when that is set)
    _target_: upright.callbacks.CosineToEnd
    warmup: 0.03
    min_lr_ratio: 0.01
