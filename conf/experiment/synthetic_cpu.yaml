# @package _global_
# The default job (python train.py): the `small` preset's ConvNeXt angle path with the up-vector head,
# trained on the embedded synthetic panoramas at 64×128 on CPU for a fixed budget of 4,400 steps with a fixed
# seed (the same model on the same CPU type and torch build; 11–20 minutes on 2 quiet cores of the project's
# Intel VM, whose speed varies by the hour, 18–31 on an AMD EPYC one: docs/benchmarks.md), then tested on 1,000 held-out synthetic panoramas with deterministic tilts
# over ±90°. A wall-clock budget instead:
# trainer.max_steps=-1 trainer.max_time=00:00:13:45 (CosineToEnd then anneals over the time).
# Why angle-only: on 2 CPU cores the full dual-branch small model trains at ~10–20 samples/s, far too few
# in 15 minutes; the angle path trains at ~170/s. For the joint model use task=joint branches=full.
defaults:
  - cpu_recipe              # experiment/cpu_recipe.yaml: up-vector head, chord loss, AdamW, cosine to the end
  - override /data: synthetic
  - override /model: small
  - override /task: angle
  - override /branches: convnext_cp_hfm_ca
  - _self_
model:
  test_ensemble: 8         # test as `upright predict` answers: rotation ensembling over 8 exact copies
                           # (test/single/* keeps the one pass); training and validation are unchanged
data:
  height: 64
  batch_size: 32
trainer:
  deterministic: true      # torch.use_deterministic_algorithms: the same model from the same seed (cost: sweeps/default_job.sh)
  max_steps: 4400           # the budget: fixed, so the result does not depend on the machine's load
  check_val_every_n_epoch: 2
task_name: synthetic_cpu
