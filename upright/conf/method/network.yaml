# The trained network alone (upright.methods.NetworkMethod).
# checkpoint: null = the shipped real-photo model (upright/weights/); else a train.py checkpoint.
_target_: upright.methods.NetworkMethod
checkpoint: null
ensemble: 8             # rotation ensembling: K exactly rotated copies (yaw shifts and mirrors); 1 = off
refine_steps: 1         # iterative refinement: correct by the estimate, estimate the residual, compose; 0 = off
early_ensemble: null    # copies in the refinement steps before the last (null = ensemble); the last keeps ensemble's
calibration: null       # confidence curves (JSON); null = the shipped ones for the shipped model
generate: false         # also the network's generated upright image (mode=lut; needs a LUT head)
device: cpu
batch_size: 16
readout: auto           # where the up vector is read: auto (the up-field head if any, else the angle head)
refiner: auto           # network of the refinement steps: auto (the shipped refiner for the shipped model), self, or a file
far_move_deg: 15.0      # a refined answer moved further than this (degrees; the refiner trains on ±15°) gets at most confidence 0.5; null = off
