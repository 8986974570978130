# Tilts uniform in ±90° per angle (continuous; integer: true rounds like the authors' lists).
max_pitch: 90
max_roll: 90
integer: false
