# Any directory tree of upright ERP panoramas: data.source.root=/path/to/panos. Splits are taken from
# split_file sections (markdown "## train" + "- name" lines) or, by default, the same folder for all three
# (set data.val.root / data.test.root to other folders for real use).
_target_: upright.data.PanoramaDataModule
height: 256
batch_size: 6
eval_batch_size: 6
num_workers: 4
pin_memory: true
val_seed: 1
test_seed: 2
tilt: ${tilts}
eval_tilt: null
augmentation:
  yaw: true
  flip: 0.5
  brightness: 0.2
  contrast: 0.2
  saturation: 0.2
  splice: 0.0           # P(longitudes or a polar cap come from another upright sample)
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
