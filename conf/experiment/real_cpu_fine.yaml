# @package _global_
# The refinement network shipped beside real_cpu (upright/weights/real_cpu_fine.pt, see its MODEL_CARD.md):
# the real_cpu network fine-tuned on nearly upright panoramas (tilts uniform in ±15° per angle). A network
# trained on tilts uniform in ±90° per angle has almost never seen a panorama within a few degrees of upright
# (P(|tilt| < 5°) ≈ 0.2 %) and is least precise exactly there, where a refinement step asks it for the residual
# tilt. NetworkMethod(refiner=…) runs it in the refinement steps. About ½ hour on 2 CPU cores.
#   python train.py experiment=real_cpu_fine
defaults:
  - real_cpu
  - override /tilts: r15
init_weights: ${paths.root_dir}/upright/weights/real_cpu.pt
model:
  optimizer:
    lr: 5.0e-4
trainer:
  max_steps: 2400
  check_val_every_n_epoch: 3
seed: 101
task_name: real_cpu_fine
