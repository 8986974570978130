# @package _global_
# Table VII "Only-Angle": the angle head alone (the ConvNeXt angle path; no LUT decoder).
model:
  network:
    variant: angle_only
monitor: val/up/median
monitor_mode: min
