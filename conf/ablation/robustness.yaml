# @package _global_
# Tables VIII (mosaic occlusion, 10 px cells) and IX (Gaussian noise) as evaluation sweeps of one checkpoint:
#   python eval.py -m ablation=robustness ckpt_path=PATH [data=...]
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      corruption: none,mosaic32,mosaic64,mosaic96,mosaic128,noise01,noise02,noise03,noise04,noise05
group: robustness
tags: [robustness]
