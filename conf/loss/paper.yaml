# @package model.loss
# Loss as written in the paper (Eqs. 12-16): L1 LUT, (‖v‖-1)² unit-sphere term (Eq. 14's L2), alpha=beta=1, gamma=10,
# lambda=1, tau=10, LUT-image L1 once, every term differentiable (PSNR too).
# LPIPS needs local weights (see upright/metrics/lpips.py for the key layout); null = term skipped, one warning.
alpha: 1.0
beta: 1.0
gamma: 10.0
lpips_weight: 1.0          # lambda, Eq. 15
tau: 10.0                  # Eq. 15
angle_loss: smooth_l1      # smooth_l1 | chord (up-vector head)
smooth_l1_beta: 1.0
angle_image_weight: 1.0    # L1(correct(tilted, predicted angles), upright), Eq. 12
lut_loss: l1               # l1 | mse
lut_weight: 1.0
lut_image_weight: 1.0      # L1(sample(tilted, predicted LUT), upright), Eq. 13
unit_sphere: norm_l2       # norm_l2: (‖v‖-1)² | norm: |‖v‖-1| | squared_norm: |‖v‖²-1|
unit_weight: 1.0
unit_sphere_grad: true
lut_image_grad: true
lpips_grad: true
psnr_grad: true
lpips_path: null           # one file: torchvision vgg16 features.N.* + lpips lin{k}.model.1.weight
lpips_vgg_path: null       # or two files: torchvision vgg16 state dict ...
lpips_lin_path: null       # ... + lpips weights/v0.1/vgg.pth
psnr_floor: 1.0
