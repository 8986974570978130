# What every DataModule config shares (data=synthetic, folder, real_mix and the configs built on them; each
# overrides only what differs): the upright.data.PanoramaDataModule with its loader settings, the seeds of the
# deterministic validation/test tilts, the tilt ranges and the label-free augmentation, whose values are the
# defaults of upright.data.transforms.Augmentation (the data/augmentation group, stored by
# upright.config.register_configs: data.augmentation.flip=0 etc. override them).
defaults:
  - _self_
  - augmentation: default
_target_: upright.data.PanoramaDataModule
height: 256             # ERP height; width 2·height, cube faces height/2
batch_size: 6
eval_batch_size: 6
num_workers: 4
pin_memory: true
val_seed: 1             # validation tilts: a function of (val_seed, index)
test_seed: 2            # test tilts: a function of (test_seed, index)
tilt: ${tilts}
eval_tilt: null
