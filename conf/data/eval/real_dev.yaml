# @package data
# Validate and test on the 22 panoramas of the real dev split (../shared/data/real_panoramas, SPLITS.md).
val:
  _target_: upright.data.FolderPanoramas
  _partial_: true
  root: ${data.source.dev_root}
  split_file: ${data.source.dev_root}/SPLITS.md
  split: dev
  validate: true
  cache: true
test:
  _target_: upright.data.FolderPanoramas
  _partial_: true
  root: ${data.source.dev_root}
  split_file: ${data.source.dev_root}/SPLITS.md
  split: dev
  validate: true
  cache: true
