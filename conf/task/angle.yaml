# @package _global_
# Table VII "Only-Angle": the angle head alone (the ConvNeXt angle path; no LUT decoder).
model:
  network:
    heads: angle             # joint | angle | lut; the encoder comes from branches/
monitor: val/up/median
monitor_mode: min
