"""Panorama geometry: the conventions of docs/conventions.md §1 as pure, batched torch functions.

Every other module (data, models, losses, metrics, classical) uses these; nothing re-derives the maths.

ERP pixel (i, j), 0-based, row i from the top, column j from the left, image H×W (W == 2H)::

    lon = (j + 0.5) / W · 2π − π        (0 at the centre column, increasing to the right)
    lat = π/2 − (i + 0.5) / H · π       (+90° at the top row)
    d   = (cos lat · cos lon,  cos lat · sin lon,  sin lat)      z is up

Rotation (paper Eq. 17): R(p, r) = Ry(p) · Rx(r). A camera tilted by (p, r) sees the upright direction x at
x′ = R·x, so ``tilted(d′) = upright(Rᵀ·d′)`` and ``upright(d) = tilted(R·d)``. The LUT of an upright pixel
is ``R·d(i, j)``: the direction in the tilted image to sample.

Sampling is bilinear and pixel-centre exact; longitude wraps across the ±180° seam, latitude clamps at
the poles. Cubemaps follow ``py360convert.e2c(img, face_w, cube_format="list")``: faces F, R, B, L, U, D.
"""

from upright.geometry.cube import cube_face_directions, cube_to_erp, erp_to_cube
from upright.geometry.rotation import (
    nearest_rotation,
    rotation_matrix,
    rotation_matrix_double,
    rotation_to_angles,
    up_vector,
    up_vector_to_angles,
)
from upright.geometry.sphere import (
    column_directions,
    correct,
    correct_array,
    correct_bands,
    correct_uint8,
    directions_to_pixels,
    erp_directions,
    from_column_frames,
    lut_rotation,
    sample_directions,
    tilt,
    to_column_frames,
    up_field,
    up_from_field,
    upright_lut,
)

__all__ = [
    "column_directions",
    "correct",
    "correct_array",
    "correct_bands",
    "correct_uint8",
    "cube_face_directions",
    "cube_to_erp",
    "directions_to_pixels",
    "erp_directions",
    "erp_to_cube",
    "from_column_frames",
    "lut_rotation",
    "nearest_rotation",
    "rotation_matrix",
    "rotation_matrix_double",
    "rotation_to_angles",
    "sample_directions",
    "tilt",
    "to_column_frames",
    "up_field",
    "up_from_field",
    "up_vector",
    "up_vector_to_angles",
    "upright_lut",
]
