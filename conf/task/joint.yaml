# @package _global_
# Both heads (angles + LUT), trained jointly (Table VII "Full"). The variant comes from branches/.
monitor: val/up/median
monitor_mode: min
