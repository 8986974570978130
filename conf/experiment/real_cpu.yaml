# @package _global_
# The shipped real-photo model (upright/weights/, see its MODEL_CARD.md): the main job's angle path (small
# preset ConvNeXt + CP + HFM + CA, up-vector head, chord loss) trained on synthetic + every trainable real
# panorama (data=real_mix) with camera artefacts, for a fixed step budget with a fixed seed, so that the
# same command gives the same model on the same CPU type and torch build. Input 128×256 (at 64×128 the network sees ~2.8° per pixel
# and stays near 9° on real photos). About 1½ hours on 2 CPU cores.
#   python train.py experiment=real_cpu
defaults:
  - cpu_recipe              # experiment/cpu_recipe.yaml: up-vector head, chord loss, AdamW, cosine to the end
  - override /data: real_mix
  - override /model: small
  - override /task: angle
  - override /branches: convnext_cp_hfm_ca
  - _self_
data:
  height: 128
  batch_size: 32
trainer:
  max_steps: 7200
  check_val_every_n_epoch: 5
seed: 100
task_name: real_cpu
