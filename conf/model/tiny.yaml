# A micro model for tests and debugging: the small system (model/small.yaml) with the tiny preset.
defaults:
  - small
  - _self_
network:
  preset: tiny
