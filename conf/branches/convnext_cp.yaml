# @package model.network
# Table VI row 3: + circular padding (stage 1, as the released code).
encoder: cnn       # cnn | vit | dual; the heads come from task/
circular_padding: stage1
hfm: false
channel_attention: false
