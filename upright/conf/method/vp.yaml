# Training-free: vertical vanishing direction / horizon from straight lines (upright.methods.LineMethod).
# Declines (no answer) when the line evidence is weak.
_target_: upright.methods.LineMethod
vp: {}                  # upright.classical.VPConfig fields, e.g. {height: 512, inlier_deg: 1.5}
