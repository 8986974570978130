# W&B sweep of the alignment comparison (SUN360): implicit vs explicit.
# Its grid is the rows of `python train.py -m ablation=alignment` (tests/test_suite.py composes both); each agent
# run is one row: `python train.py ablation=alignment hydra.mode=RUN alignment=<row>`, logged to W&B as `alignment/<row>`.
#   wandb sweep sweeps/alignment.yaml          # prints SWEEP_ID
#   wandb agent ENTITY/upright/SWEEP_ID     # on every machine that should take rows
# Append overrides to `command` (e.g. experiment=cpu_tables); see sweeps/README.md.
program: train.py
name: alignment
method: grid
metric:
  name: val/up/median
  goal: minimize
parameters:
  alignment:
    values: [imp, exp]
command:
  - ${env}
  - ${interpreter}
  - ${program}
  - ablation=alignment
  - hydra.mode=RUN          # one job per agent run (the ablation file asks for a multirun)
  - logger=wandb
  - logger.wandb.offline=false
  - ${args_no_hyphens}
