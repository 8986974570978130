# Train on the 60 real panoramas of ../shared/data/real_panoramas_train (which may be trained on), validate
# and test on the 22 of the real dev split. Decoded images are cached in memory (a small set).
defaults:
  - folder
  - _self_
height: 64
batch_size: 32
num_workers: 0
pin_memory: false
source:
  root: ${paths.root_dir}/../shared/data/real_panoramas_train
  dev_root: ${paths.root_dir}/../shared/data/real_panoramas
train:
  cache: true
val:
  root: ${data.source.dev_root}
  split_file: ${data.source.dev_root}/SPLITS.md
  split: dev
  cache: true
test:
  root: ${data.source.dev_root}
  split_file: ${data.source.dev_root}/SPLITS.md
  split: dev
  cache: true
