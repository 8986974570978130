# Matterport3D upright panoramas: data.source.root with train/, val/, test/ sub-folders.
defaults:
  - folder
  - _self_
source:
  root: ${paths.data_dir}/m3d
train:
  root: ${data.source.root}/train
val:
  root: ${data.source.root}/val
test:
  root: ${data.source.root}/test
