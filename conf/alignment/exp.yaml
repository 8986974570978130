# @package model.network
# Explicit alignment: tokens inverse-patchified to cube faces, then upright.geometry.cube_to_erp.
alignment: exp
