# @package _global_
# The shipped real-photo model (upright/weights/, see its MODEL_CARD.md): the main job's angle path (small
# preset ConvNeXt + CP + HFM + CA, up-vector head, chord loss) trained on synthetic + every trainable real
# panorama (data=real_mix) with camera artefacts, for a fixed step budget with a fixed seed, so that the
# same command gives the same model on any machine. Input 128×256 (at 64×128 the network sees ~2.8° per pixel
# and stays near 9° on real photos). About 1½ hours on 2 CPU cores.
#   python train.py experiment=real_cpu
defaults:
  - override /data: real_mix
  - override /model: small
  - override /task: angle
  - override /branches: convnext_cp_hfm_ca
  - override /trainer: cpu
data:
  height: 128
  batch_size: 32
model:
  network:
    angle_head: up
    angle_pool: flatten
  loss:
    angle_loss: chord
  optimizer:
    _target_: torch.optim.AdamW
    lr: 2.0e-3
    weight_decay: 0.05
  scheduler: null           # callbacks.cosine_to_end anneals over max_steps
trainer:
  max_epochs: -1
  max_steps: 7200
  check_val_every_n_epoch: 5
callbacks:
  cosine_to_end:
    _target_: upright.callbacks.CosineToEnd
    warmup: 0.03
    min_lr_ratio: 0.01
seed: 100
task_name: real_cpu
