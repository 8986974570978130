# @package model.network
# Table VI row 4: + the high-frequency module (HFEConvBlk).
encoder: cnn       # cnn | vit | dual; the heads come from task/
circular_padding: stage1
hfm: true
channel_attention: false
