# @package model.network
# Table VI row 2: the original ConvNeXt branch alone (zero padding, no HFM, no CA).
variant: cnn_only
circular_padding: none
hfm: false
channel_attention: false
