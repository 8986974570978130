# One GPU. precision: 32-true (the paper) | bf16-mixed | 16-mixed.
defaults:
  - cpu
  - _self_
accelerator: gpu
devices: 1
precision: 32-true
