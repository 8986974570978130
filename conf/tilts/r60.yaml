# Tilts uniform in ±60° per angle (continuous; integer: true rounds like the authors' lists).
max_pitch: 60
max_roll: 60
integer: false
