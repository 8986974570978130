# @package _global_
# Both heads (angles + LUT), trained jointly (Table VII "Full"). The encoder comes from branches/.
model:
  network:
    heads: joint
monitor: val/up/median
monitor_mode: min
