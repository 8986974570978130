# @package _global_
# Overfit a couple of batches (a model that cannot do this has a bug).
trainer:
  overfit_batches: 2
  max_epochs: 50
