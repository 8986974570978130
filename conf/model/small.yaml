# A CPU-trainable model with the paper's structure (384 tokens, five taps, five fusion scales).
# Network switches: model.network.* (typed: upright/config.py); the loss: loss/ group -> model.loss.
_target_: upright.systems.NetworkSystem
_recursive_: false      # the system builds network, loss and optimiser from plain data itself
network:
  preset: small
  img_height: ${data.height}
optimizer:
  _target_: torch.optim.Adam
  lr: 1e-3
scheduler: null
scheduler_interval: epoch
metrics:
  fid_weights: null     # local pytorch-fid Inception weights (pt_inception-2015-12-05-*.pth); null = FID skipped
  lpips_path: null      # local LPIPS (VGG, v0.1) weights; null = LPIPS skipped
  nrmse_normalise: gt   # gt (ours, IM3) | pred (the released MATLAB NRMSE_NMAE.m)
  decimals: null        # 2 = round predictions like AnglePerfomanceTest.m
sample_every_n_val_steps: 50
num_samples: 4
