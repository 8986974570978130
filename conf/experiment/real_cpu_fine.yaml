# @package _global_
# The start of the shipped refiner's last stage (experiment=real_cpu_fine_hr; upright/weights/MODEL_CARD.md):
# the real_cpu network fine-tuned on nearly upright panoramas (tilts uniform in ±15° per angle). A network
# trained on tilts uniform in ±90° per angle has almost never seen a panorama within a few degrees of upright
# (P(|tilt| < 5°) ≈ 0.2 %) and is least precise exactly there, where a refinement step asks it for the residual
# tilt. NetworkMethod(refiner=…) runs it in the refinement steps. About ½ hour on 2 CPU cores.
#   python train.py experiment=real_cpu_fine [init_weights=PATH/real_cpu.pt]
defaults:
  - real_cpu
  - override /tilts: r15
init_weights: ${paths.root_dir}/outputs/reproduce/real_cpu.pt   # where `upright reproduce-weights outputs/reproduce` writes it (it passes its own OUT)
model:
  optimizer:
    lr: 5.0e-4
trainer:
  max_steps: 2400
  check_val_every_n_epoch: 3
seed: 101
task_name: real_cpu_fine
