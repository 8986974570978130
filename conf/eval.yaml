# python eval.py ckpt_path=PATH [data=...] [corruption=...]      the checkpoint's own test (angle + image metrics)
# python eval.py method=network|vp|hybrid [ckpt_path=PATH] ...    an upright method (upright/conf/method/*.yaml);
#   without ckpt_path the network is the shipped real-photo model; e.g. method.ensemble=1 method.refine_steps=0
defaults:
  - schema
  - paths: default
  - data: synthetic
  - tilts: r90
  - trainer: cpu
  - logger: csv
  - launcher: local
  - hydra: default
  - corruption: none
  - method: null
  - _self_
  - experiment: null
  - ablation: null
  - debug: null
  - optional local: default

task_name: eval
tags: [dev]
group: ${task_name}
seed: 100
ckpt_path: null         # a checkpoint of train.py (the network of method=network|hybrid; else the shipped one)
print_metrics: true
test_ensemble: null     # the checkpoint's test by K exact rotated copies (as upright predict answers); null keeps its own
metrics:                # override the checkpoint's metric options (null keeps the checkpoint's)
  fid_weights: null     # local pytorch-fid Inception weights: FID for a checkpoint trained without them
  lpips_path: null      # local LPIPS (VGG, v0.1) weights
hydra:
  searchpath:
    - pkg://upright.conf  # the method group lives in the package (upright/conf/method/), shared with predict
