# @package _global_
# One SLURM job per multirun row: pip install hydra-submitit-launcher (optional), then
#   python train.py -m ablation=table6 launcher=submitit_slurm hydra.launcher.partition=gpu
defaults:
  - override /hydra/launcher: submitit_slurm
hydra:
  launcher:
    timeout_min: 2880
    gpus_per_node: 1
    tasks_per_node: 1
    cpus_per_task: 8
    mem_gb: 64
    nodes: 1
    name: ${task_name}
