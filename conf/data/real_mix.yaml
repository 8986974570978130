# Train on the embedded synthetic pool mixed with every trainable real set (../shared/data/real_panoramas_train
# and real_panoramas_train2, 183 panoramas that may be trained on), with fresh continuous tilts, label-free
# augmentation and camera artefacts; validate and test on the 22 panoramas of the real dev split (never trained
# on). Elsewhere set data.source.real_train / real_train2 / dev_root to your own folders.
defaults:
  - eval: real_dev        # validation/test sets (data/eval/): real_dev | synthetic
  - datamodule            # data/datamodule.yaml: the shared DataModule settings and augmentation
  - _self_
height: 64
batch_size: 32
eval_batch_size: 50
num_workers: 0          # every image is decoded once and cached in memory
pin_memory: false
augmentation:
  saturation: 0.3       # the other augmentation settings: upright.data.transforms.Augmentation's defaults
artefacts:              # upright.data.artefacts.CameraArtefacts, on the tilted training image
  probability: 0.3
corruption: ${corruption}
source:
  real_train: ${paths.root_dir}/../shared/data/real_panoramas_train
  real_train2: ${paths.root_dir}/../shared/data/real_panoramas_train2
  dev_root: ${paths.root_dir}/../shared/data/real_panoramas
  # k-fold cross-validation over the two trainable sets: train without fold cv_fold of cv_folds (0 = off: every
  # panorama), then score that fold: upright benchmark real --root <both sets> --split fold:<cv_fold>/<cv_folds>
  cv_folds: 0
  cv_fold: 0
train:
  _target_: upright.data.MixedPanoramas
  _partial_: true
  parts:
    synthetic:
      _target_: upright.data.SyntheticPanoramas
      _partial_: true
      length: 4000
      seed: 0
      kind: null
      # P(a scene's walls, and apart its floor, wear a patch cut from a trainable real panorama)
      texture_probability: 0.0
      texture_roots: [ "${data.source.real_train}", "${data.source.real_train2}" ]
      clutter: 0.0          # extra objects per scene: ~3·clutter pictures + furniture, or street furniture + poles
      lighting: 0.0         # P(a scene casts shadows: the sun's outdoors; the lamps' and sunlight through a window indoors)
      texture_cv_folds: ${data.source.cv_folds}   # the textures, too, only from the training folds
      texture_cv_fold: ${data.source.cv_fold}
    real_train:
      _target_: upright.data.FolderPanoramas
      _partial_: true
      root: ${data.source.real_train}
      cache: true
      cv_folds: ${data.source.cv_folds}
      cv_fold: ${data.source.cv_fold}
    real_train2:
      _target_: upright.data.FolderPanoramas
      _partial_: true
      root: ${data.source.real_train2}
      cache: true
      cv_folds: ${data.source.cv_folds}
      cv_fold: ${data.source.cv_fold}
  repeats:              # per epoch: 4,000 synthetic + 183 × 20 real ≈ 48 % real samples
    synthetic: 1
    real_train: 20
    real_train2: 20
