# Any directory tree of upright ERP panoramas: data.source.root=/path/to/panos. Splits are taken from
# split_file sections (markdown "## train" + "- name" lines) or, by default, the same folder for all three
# (set data.val.root / data.test.root to other folders for real use).
defaults:
  - datamodule            # data/datamodule.yaml: 256×512, batch 6, 4 workers, the shared augmentation
  - _self_
corruption: ${corruption}
source:
  root: ???             # data.source.root=/path/to/panoramas
train:
  _target_: upright.data.FolderPanoramas
  _partial_: true
  root: ${data.source.root}
val:
  _target_: upright.data.FolderPanoramas
  _partial_: true
  root: ${data.source.root}
  validate: true
test:
  _target_: upright.data.FolderPanoramas
  _partial_: true
  root: ${data.source.root}
  validate: true
