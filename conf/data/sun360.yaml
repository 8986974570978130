# SUN360 upright panoramas (indoor/outdoor/others), 70/15/15: point data.source.root at the upright images,
# one sub-folder per split (train/, val/, test/). Tilts are drawn on the fly, ±90° as in the paper.
defaults:
  - folder
  - _self_
source:
  root: ${paths.data_dir}/sun360
train:
  root: ${data.source.root}/train
val:
  root: ${data.source.root}/val
test:
  root: ${data.source.root}/test
