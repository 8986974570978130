# @package _global_
# Table VII "Only-Image": the LUT head alone (fused encoder + decoder; no angle head).
model:
  network:
    heads: lut             # joint | angle | lut; the encoder comes from branches/
monitor: val/image/nmae
monitor_mode: min
