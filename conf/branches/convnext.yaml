# @package model.network
# Table VI row 2: the original ConvNeXt branch alone (zero padding, no HFM, no CA).
encoder: cnn       # cnn | vit | dual; the heads come from task/
circular_padding: none
hfm: false
channel_attention: false
