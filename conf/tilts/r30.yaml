# Tilts uniform in ±30° per angle (continuous; integer: true rounds like the authors' lists).
max_pitch: 30
max_roll: 30
integer: false
