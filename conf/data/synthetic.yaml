# The embedded procedural panoramas (upright.synthetic): nothing to download.
defaults:
  - eval: synthetic       # validation/test sets (data/eval/): synthetic | real_dev
  - datamodule            # data/datamodule.yaml: the shared DataModule settings and augmentation
  - _self_
height: 64              # ERP height; width 2·height, cube faces height/2
batch_size: 32
eval_batch_size: 50
num_workers: 0          # the scene pools are pre-rendered in memory; workers would only copy them
pin_memory: false
corruption: ${corruption}
source:                 # what the folder datasets interpolate; the synthetic scenes need none of it, but a
  cv_folds: 0           # cross-validation override (data.source.cv_folds=K, as reproduce-weights' fold stages
  cv_fold: 0            # pass) composes here too and changes nothing
train:
  _target_: upright.data.SyntheticPanoramas
  _partial_: true
  length: 4000          # distinct training scenes (fresh tilts every epoch)
  seed: 0
  kind: null          # null = mixed (60% indoor, 30% outdoor, 10% sparse) | indoor | outdoor | sparse
  cache: true
