# @package _global_
# The default job (python train.py): the `small` preset's ConvNeXt angle path with the up-vector head,
# trained on the embedded synthetic panoramas at 64×128 on CPU in under 15 minutes, then tested on 1,000
# held-out synthetic panoramas with deterministic tilts over ±90°.
# Why angle-only: on 2 CPU cores the full dual-branch small model trains at ~10–20 samples/s, far too few
# in 15 minutes; the angle path trains at ~200/s. For the joint model use task=joint branches=full.
defaults:
  - override /data: synthetic
  - override /model: small
  - override /task: angle
  - override /branches: convnext_cp_hfm_ca
  - override /trainer: cpu
data:
  height: 64
  batch_size: 32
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
  scheduler:
    _target_: torch.optim.lr_scheduler.CosineAnnealingLR
    T_max: ${trainer.max_epochs}
    eta_min: 1.0e-5
trainer:
  max_epochs: 30
  max_time: "00:00:12:00"   # a slower machine stops early rather than overrun the 15-minute budget
task_name: synthetic_cpu
