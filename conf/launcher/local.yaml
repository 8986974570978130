# @package _global_
# Jobs run one after another in this process (Hydra's basic launcher). A failing job does not stop the others.
