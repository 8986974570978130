# @package _global_
# Table VII "Only-Image": the LUT head alone (fused encoder + decoder; no angle head).
model:
  network:
    variant: lut_only
monitor: val/image/nmae
monitor_mode: min
