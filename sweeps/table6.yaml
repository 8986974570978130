# W&B sweep of Table VI (component ablation, M3D, imp alignment): one run per network.
# Its grid is the rows of `python train.py -m ablation=table6` (tests/test_suite.py composes both); each agent
# run is one row: `python train.py ablation=table6 hydra.mode=RUN branches=<row>`, logged to W&B as `table6/<row>`.
#   wandb sweep sweeps/table6.yaml          # prints SWEEP_ID
#   wandb agent ENTITY/upright/SWEEP_ID     # on every machine that should take rows
# Append overrides to `command` (e.g. experiment=cpu_tables); see sweeps/README.md.
program: train.py
name: table6
method: grid
metric:
  name: val/up/median
  goal: minimize
parameters:
  branches:
    values: [vit_only, convnext, convnext_cp, convnext_cp_hfm, convnext_cp_hfm_ca, full]
command:
  - ${env}
  - ${interpreter}
  - ${program}
  - ablation=table6
  - hydra.mode=RUN          # one job per agent run (the ablation file asks for a multirun)
  - logger=wandb
  - logger.wandb.offline=false
  - ${args_no_hyphens}
