model:
  _target_: upright.systems.NetworkSystem
  _recursive_: false
  network:
    preset: small
    variant: null
    encoder: cnn
    heads: angle
    alignment: imp
    img_height: 256
    circular_padding: all
    hfm: false
    channel_attention: false
    ca_ratio: null
    lut_output: null
    imp_shared_projection: null
    angle_head: up
    angle_pool: flatten
    angle_grid:
    - 4
    - 8
    up_field: null
    vit_mlp_dim: null
    erp_imagenet_norm: null
    cube_imagenet_norm: null
    ls_init: null
    pretrained_path: imagenet
    backbone: efficientnet_lite0
    convnext_depths: null
    convnext_dims: null
    vit_dim: null
    vit_depth: null
    vit_heads: null
    vit_dim_head: null
    vit_taps: null
  loss:
    alpha: 1.0
    beta: 10.0
    gamma: 10.0
    lpips_weight: 1.0
    tau: 10.0
    angle_loss: chord
    smooth_l1_beta: 1.0
    angle_image_weight: 1.0
    lut_loss: mse
    lut_weight: 1.0
    lut_image_weight: 2.0
    unit_sphere: squared_norm
    unit_weight: 1.0
    unit_sphere_grad: false
    lut_image_grad: false
    lpips_grad: false
    psnr_grad: false
    lpips_path: null
    lpips_vgg_path: null
    lpips_lin_path: null
    psnr_floor: 1.0
    field_weight: 1.0
  optimizer:
    _target_: torch.optim.AdamW
    lr: 0.0003
    weight_decay: 0.05
  scheduler: null
  scheduler_interval: epoch
  metrics:
    fid_weights: null
    lpips_path: null
    nrmse_normalise: gt
    decimals: null
  sample_every_n_val_steps: 50
  num_samples: 4
  test_ensemble: 1
paths:
  root_dir: /work/main
  data_dir: /work/main/data
  log_dir: /work/main/outputs
  output_dir: /work/main/outputs/refiner_synth/fold1
data:
  val:
    _target_: upright.data.FolderPanoramas
    _partial_: true
    root: /work/main/../shared/data/real_panoramas
    split_file: /work/main/../shared/data/real_panoramas/SPLITS.md
    split: dev
    validate: true
    cache: true
  test:
    _target_: upright.data.FolderPanoramas
    _partial_: true
    root: /work/main/../shared/data/real_panoramas
    split_file: /work/main/../shared/data/real_panoramas/SPLITS.md
    split: dev
    validate: true
    cache: true
  _target_: upright.data.PanoramaDataModule
  height: 256
  batch_size: 8
  eval_batch_size: 8
  num_workers: 0
  pin_memory: false
  val_seed: 1
  test_seed: 2
  tilt:
    max_pitch: 15
    max_roll: 15
    integer: false
  eval_tilt: null
  augmentation:
    yaw: true
    flip: 0.5
    brightness: 0.2
    contrast: 0.2
    saturation: 0.3
    splice: 0.0
  artefacts:
    probability: 0.3
  corruption:
    noise_std: 0.0
    mosaic_size: 0
    mosaic_block: 10
    stage: tilted
    seed: 0
  source:
    real_train: /work/main/../shared/data/real_panoramas_train
    real_train2: /work/main/../shared/data/real_panoramas_train2
    dev_root: /work/main/../shared/data/real_panoramas
    cv_folds: 3
    cv_fold: 1
    trainable: /work/main/../shared/data/real_panoramas_train*
    levels: /work/main/conf/data/levels/real_trainable.json
  train:
    _target_: upright.data.MixedPanoramas
    _partial_: true
    parts:
      synthetic:
        _target_: upright.data.SyntheticPanoramas
        _partial_: true
        length: 2000
        seed: 0
        kind: null
        texture_probability: 0.0
        texture_roots:
        - /work/main/../shared/data/real_panoramas_train
        - /work/main/../shared/data/real_panoramas_train2
        clutter: 0.0
        lighting: 0.0
        texture_cv_folds: 3
        texture_cv_fold: 1
      real_train:
        _target_: upright.data.FolderPanoramas
        _partial_: true
        root: /work/main/../shared/data/real_panoramas_train
        cache: true
        cv_folds: 3
        cv_fold: 1
      real_train2:
        _target_: upright.data.FolderPanoramas
        _partial_: true
        root: /work/main/../shared/data/real_panoramas_train2
        cache: true
        cv_folds: 3
        cv_fold: 1
      real:
        _target_: upright.data.FolderPanoramas
        _partial_: true
        root: /work/main/../shared/data/real_panoramas_train*
        cache: true
        cv_folds: 3
        cv_fold: 1
        levels: /work/main/conf/data/levels/real_trainable.json
    repeats:
      synthetic: 1
      real_train: 0
      real_train2: 0
      real: 20
tilts:
  max_pitch: 15
  max_roll: 15
  integer: false
monitor: val/up/median
monitor_mode: min
trainer:
  _target_: lightning.Trainer
  default_root_dir: /work/main/outputs/refiner_synth/fold1
  accelerator: cpu
  devices: 1
  precision: 32-true
  max_epochs: -1
  max_time: null
  check_val_every_n_epoch: 1
  log_every_n_steps: 20
  deterministic: false
  gradient_clip_val: null
  enable_model_summary: true
  num_sanity_val_steps: 0
  max_steps: 600
  limit_val_batches: 0
logger:
  csv:
    _target_: lightning.pytorch.loggers.CSVLogger
    save_dir: /work/main/outputs/refiner_synth/fold1
    name: csv
    version: ''
callbacks:
  model_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /work/main/outputs/refiner_synth/fold1/checkpoints
    filename: best
    monitor: val/up/median
    mode: min
    save_last: false
    save_top_k: 1
    auto_insert_metric_name: false
  last_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: /work/main/outputs/refiner_synth/fold1/checkpoints
    filename: last
    monitor: null
    save_top_k: 1
    save_on_train_epoch_end: false
    enable_version_counter: false
  progress_bar:
    _target_: lightning.pytorch.callbacks.RichProgressBar
  lr_monitor:
    _target_: lightning.pytorch.callbacks.LearningRateMonitor
    logging_interval: epoch
  elapsed_time:
    _target_: upright.callbacks.ElapsedTime
  cosine_to_end:
    _target_: upright.callbacks.CosineToEnd
    warmup: 0.03
    min_lr_ratio: 0.01
corruption:
  noise_std: 0.0
  mosaic_size: 0
  mosaic_block: 10
  stage: tilted
  seed: 0
task_name: real_lite0_fine_hr
tags:
- dev
group: real_lite0_fine_hr
seed: 102
train: true
test: false
ckpt_path: null
init_weights: outputs/lite0_eval/fold1.pt
print_metrics: true
