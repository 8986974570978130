# @package data
# Validate and test on held-out embedded synthetic scenes (seeded tilts: a function of (seed, index)).
val:
  _target_: upright.data.SyntheticPanoramas
  _partial_: true
  length: 200
  seed: 1000
  kind: null
  cache: true
test:
  _target_: upright.data.SyntheticPanoramas
  _partial_: true
  length: 1000
  seed: 2000
  kind: null
  cache: true
