# The 22 real panoramas of the shared dev split (validation/demo only; never train on them).
defaults:
  - folder
  - _self_
source:
  root: ${paths.root_dir}/../shared/data/real_panoramas
train: null
val:
  split_file: ${data.source.root}/SPLITS.md
  split: dev
test:
  split_file: ${data.source.root}/SPLITS.md
  split: dev
