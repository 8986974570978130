# @package model.network
# Table VI row 1: the ViT branch alone (cubemap tokens, alignment, decoder; no ConvNeXt).
encoder: vit       # cnn | vit | dual; the heads come from task/
circular_padding: none
hfm: false
channel_attention: false
