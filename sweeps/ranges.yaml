# W&B sweep of the tilt-range study (SUN360): ±30°, ±60°, ±90°.
# Its grid is the rows of `python train.py -m ablation=ranges` (tests/test_suite.py composes both); each agent
# run is one row: `python train.py ablation=ranges hydra.mode=RUN tilts=<row>`, logged to W&B as `ranges/<row>`.
#   wandb sweep sweeps/ranges.yaml          # prints SWEEP_ID
#   wandb agent ENTITY/upright/SWEEP_ID     # on every machine that should take rows
# Append overrides to `command` (e.g. experiment=cpu_tables); see sweeps/README.md.
program: train.py
name: ranges
method: grid
metric:
  name: val/up/median
  goal: minimize
parameters:
  tilts:
    values: [r30, r60, r90]
command:
  - ${env}
  - ${interpreter}
  - ${program}
  - ablation=ranges
  - hydra.mode=RUN          # one job per agent run (the ablation file asks for a multirun)
  - logger=wandb
  - logger.wandb.offline=false
  - ${args_no_hyphens}
