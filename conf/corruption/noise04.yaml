# Table IX: Gaussian noise σ = 0.04 on the tilted input (images in [0, 1]).
defaults:
  - none
noise_std: 0.04
