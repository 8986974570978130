# The paper's sizes: ConvNeXt-B + ViT-B/16 on 384 cubemap tokens (Table X: 246.7 M parameters); the small
# system (model/small.yaml) with the paper preset and the paper's learning rate.
defaults:
  - small
  - _self_
network:
  preset: paper
optimizer:
  lr: 1e-4
