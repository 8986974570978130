# Table IX: Gaussian noise σ = 0.02 on the tilted input (images in [0, 1]).
defaults:
  - none
noise_std: 0.02
