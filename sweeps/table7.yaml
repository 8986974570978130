# W&B sweep of Table VII (M3D): only-angle, only-image, full.
# Its grid is the rows of `python train.py -m ablation=table7` (tests/test_suite.py composes both); each agent
# run is one row: `python train.py ablation=table7 hydra.mode=RUN task=<row>`, logged to W&B as `table7/<row>`.
#   wandb sweep sweeps/table7.yaml          # prints SWEEP_ID
#   wandb agent ENTITY/upright/SWEEP_ID     # on every machine that should take rows
# Append overrides to `command` (e.g. experiment=cpu_tables); see sweeps/README.md.
program: train.py
name: table7
method: grid
metric:
  name: val/loss          # logged by every row (only-angle has no image keys)
  goal: minimize
parameters:
  task:
    values: [angle, lut, joint]
command:
  - ${env}
  - ${interpreter}
  - ${program}
  - ablation=table7
  - hydra.mode=RUN          # one job per agent run (the ablation file asks for a multirun)
  - logger=wandb
  - logger.wandb.offline=false
  - ${args_no_hyphens}
