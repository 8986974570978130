# Several GPUs of one node, DDP. Supported with single runs (python train.py trainer=ddp). Inside a Hydra
# multirun use launcher=submitit_slurm (one SLURM job per row); the local launcher with DDP re-launches the
# script per rank and would duplicate run directories (see README, "Clusters").
defaults:
  - gpu
  - _self_
devices: -1
strategy: ddp
sync_batchnorm: true
use_distributed_sampler: true
