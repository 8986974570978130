# Every trainable real set at once: each folder matching ../shared/data/real_panoramas_train* (today five sets,
# 304 panoramas, 208 outdoor; a later real_panoramas_train6 is picked up as it is), with the augmentation,
# camera artefacts and dev evaluation sets of real_mix. The embedded synthetic pool is left out by default
# (data.train.repeats.synthetic=1 puts it back). data.source.cv_folds / cv_fold hold one fold of every folder
# out, as `upright benchmark real --root '<pattern>' --split fold:K/N` scores it.
defaults:
  - real_mix
  - _self_
source:
  trainable: ${paths.root_dir}/../shared/data/real_panoramas_train*
  # a levels file (`upright level '<trainable>' --out FILE`): train on each listed file rotated by its residual
  # tilt, the labels then measured from the level scene (upright/data/levels.py); null = the files as they are
  levels: null
train:
  parts:
    real:
      _target_: upright.data.FolderPanoramas
      _partial_: true
      root: ${data.source.trainable}
      cache: true
      cv_folds: ${data.source.cv_folds}
      cv_fold: ${data.source.cv_fold}
      levels: ${data.source.levels}
  repeats:
    synthetic: 0
    real_train: 0
    real_train2: 0
    real: 20            # 304 × 20 = 6,080 samples per epoch
