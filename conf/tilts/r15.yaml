# Tilts uniform in ±15° per angle (continuous): the residual tilts a refinement step sees (experiment=real_cpu_fine).
max_pitch: 15
max_roll: 15
integer: false
