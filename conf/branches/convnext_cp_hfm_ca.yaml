# @package model.network
# Table VI row 5: + channel attention (Table X 'inclination only' model, 102.65 M).
encoder: cnn       # cnn | vit | dual; the heads come from task/
circular_padding: stage1
hfm: true
channel_attention: true
