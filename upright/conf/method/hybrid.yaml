# The network's answer settled by the global line evidence (upright.methods.HybridMethod): the candidate
# verticals of the whole panorama within clip(3σ, 10°, max_radius_deg) of the network's estimate (σ its
# calibrated expected error) compete; the prior is kept only when none has enough evidence. The default method.
_target_: upright.methods.HybridMethod
prior:
  _target_: upright.methods.NetworkMethod
  checkpoint: null
  ensemble: 8
  refine_steps: 1
  early_ensemble: null     # copies in the refinement steps before the last (null = ensemble; sweeps/results/refine_two_steps/)
  calibration: null
  generate: false
  device: cpu
  batch_size: 16
  readout: auto
  refiner: auto
  far_move_deg: 15.0       # a refined answer moved further than this (degrees; the refiner trains on ±15°) gets at most confidence 0.5; null = off
vp: {}
max_radius_deg: 45.0
first_centre: wide      # seek the lines first around the refined answer with the unrefined answer's wider sigma (initial: around
                        # the unrefined answer; none: the refined answer only), then around the refined answer
zenith_rule_deg: 30.0   # an unsure prior yields to a sure line answer within 30° of the camera's zenith; null = off
zenith_rule_max_turn_deg: 70.0  # ... but not to one this far from it (a horizontal axis of a camera tilted > 60°)
skyline: null          # sky/ground boundary candidate (upright.classical.skyline.SkylineConfig fields, {} = its
                       # defaults); off: on the trainable real sets it only competed with the horizon candidate
far_confidence: 0.5      # the most confidence of a line answer more than far_sigmas σ (and 5°) from the prior
far_sigmas: 2.0
weak_score: 0.15         # ... and of a weak line answer (score below this) more than weak_far_deg from the prior's
weak_far_deg: 6.0        # final answer
