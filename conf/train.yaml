# python train.py [group=option ...] [key=value ...]
# The default job trains the `small` preset on the embedded synthetic panoramas on CPU and tests it on a
# held-out synthetic set of 1,000 deterministic tilts over ±90° (see README).
defaults:
  - schema
  - paths: default
  - data: synthetic
  - tilts: r90
  - model: small
  - alignment: imp
  - branches: full
  - task: joint
  - loss: official        # the released code's loss (only its live terms train); loss=paper: Eqs. 12-16 as written
  - trainer: cpu
  - logger: csv
  - callbacks: default
  - launcher: local
  - hydra: default
  - corruption: none
  - _self_
  # override groups come last
  - experiment: synthetic_cpu   # the default CPU job, for data=synthetic only (upright/recipes.py); paper runs: experiment=sun360_imp etc.
  - ablation: null
  - debug: null
  - optional local: default

task_name: train
tags: [dev]
group: ${task_name}     # W&B group (ablation files set it to the table)
seed: 100
train: true
test: true
ckpt_path: null         # resume training from this checkpoint
init_weights: null      # start the network from these weights (checkpoint or shipped .pt): fine-tuning, fresh optimiser
print_metrics: true
