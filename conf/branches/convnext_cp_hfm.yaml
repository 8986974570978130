# @package model.network
# Table VI row 4: + the high-frequency module (HFEConvBlk).
variant: cnn_only
circular_padding: stage1
hfm: true
channel_attention: false
