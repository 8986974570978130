# @package model.loss
# Loss as the released code trains it (TRN forward_batch):
#   angle: SmoothL1(angles, degrees) + L1(angle-corrected image)                    (with gradient)
#   LUT:   10 * (MSE(LUT) + |‖v‖²-1| + 2 * L1(LUT-resampled image))                 (gradient: MSE only)
#   perceptual: 10 * (LPIPS + 10 / PSNR)                                             (no gradient)
# The released code computed the unit-sphere, LUT-image, LPIPS and PSNR terms under torch.no_grad()/numpy:
# their values enter the logged total but they train nothing.
alpha: 1.0
beta: 10.0
gamma: 10.0
lpips_weight: 1.0
tau: 10.0
angle_loss: smooth_l1      # smooth_l1 | chord (up-vector head)
smooth_l1_beta: 1.0
angle_image_weight: 1.0
lut_loss: mse
lut_weight: 1.0
lut_image_weight: 2.0      # counted twice in the released code
unit_sphere: squared_norm
unit_weight: 1.0
unit_sphere_grad: false
lut_image_grad: false
lpips_grad: false
psnr_grad: false
lpips_path: null
lpips_vgg_path: null
lpips_lin_path: null
psnr_floor: 1.0
