# @package model.network
# Table VI row 1: the ViT branch alone (cubemap tokens, alignment, decoder; no ConvNeXt).
variant: vit_only
circular_padding: none
hfm: false
channel_attention: false
