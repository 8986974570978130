# python eval.py ckpt_path=PATH [data=...] [corruption=...] [method=network|vp|hybrid]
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
  - _self_
  - experiment: null
  - ablation: null
  - debug: null
  - optional local: default

task_name: eval
tags: [dev]
group: ${task_name}
seed: 100
ckpt_path: null         # a checkpoint of train.py (required for method=network|hybrid)
method: network         # network | vp | hybrid
print_metrics: true
classical:               # method=vp|hybrid (upright.classical)
  window_deg: 10.0       # hybrid: search radius around the network's estimate
  vp: {}                 # VPConfig overrides, e.g. {height: 512, inlier_deg: 1.5}
