# @package model.network
# Table VI row 6: the full dual-projection fusion network (ConvNeXt + ViT, CP, HFM, CA).
encoder: dual       # cnn | vit | dual; the heads come from task/
circular_padding: stage1
hfm: true
channel_attention: true
