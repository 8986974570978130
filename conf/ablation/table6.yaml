# @package _global_
# Table VI (M3D, Imp): one job per row, in the table's order.
#   python train.py -m ablation=table6 [experiment=...] [debug=fdr]
defaults:
  - override /experiment: m3d_imp
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      branches: vit_only,convnext,convnext_cp,convnext_cp_hfm,convnext_cp_hfm_ca,full
group: table6
tags: [table6]
