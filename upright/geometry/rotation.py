"""Rotations of the camera: paper Eq. 17, R(p, r) = Ry(p) · Rx(r), angles in degrees at the interface.

    R(p, r) = [[ cos p,  sin p sin r,  sin p cos r],
               [ 0,      cos r,       −sin r      ],
               [−sin p,  cos p sin r,  cos p cos r]]

Its third column R·ẑ = (sin p cos r, −sin r, cos p cos r) is where the world's up direction appears in the
tilted camera (the "up vector"); (p, r) is recovered from it uniquely for |p|, |r| ≤ 90°.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import Tensor

Angle = float | Tensor


def _as_tensor(value: Angle, like: Tensor | None = None) -> Tensor:
    if isinstance(value, Tensor):
        return value
    if like is not None:
        return torch.as_tensor(value, device=like.device, dtype=like.dtype)
    return torch.as_tensor(value, dtype=torch.float32)


def angles_as_tensors(pitch: Angle, roll: Angle) -> tuple[Tensor, Tensor]:
    """Return (pitch, roll) as broadcast tensors on a common device and floating dtype."""
    like = pitch if isinstance(pitch, Tensor) else roll if isinstance(roll, Tensor) else None
    p, r = _as_tensor(pitch, like), _as_tensor(roll, like)
    dtype = torch.promote_types(p.dtype, r.dtype)
    if not dtype.is_floating_point:
        dtype = torch.get_default_dtype()
    return torch.broadcast_tensors(p.to(dtype), r.to(dtype))


def rotation_matrix(pitch: Angle, roll: Angle) -> Tensor:
    """R(p, r) = Ry(p)·Rx(r) for angles in degrees; shapes broadcast, result ``...×3×3``."""
    p, r = angles_as_tensors(pitch, roll)
    p, r = torch.deg2rad(p), torch.deg2rad(r)
    cp, sp, cr, sr = torch.cos(p), torch.sin(p), torch.cos(r), torch.sin(r)
    zero = torch.zeros_like(p)
    rows = (
        torch.stack([cp, sp * sr, sp * cr], -1),
        torch.stack([zero, cr, -sr], -1),
        torch.stack([-sp, cp * sr, cp * cr], -1),
    )
    return torch.stack(rows, -2)


def rotation_to_angles(rotation: Tensor) -> Tensor:
    """(pitch, roll) in degrees, ``...×2``, of a rotation ``...×3×3`` of the form Ry(p)·Rx(r)."""
    pitch = torch.atan2(-rotation[..., 2, 0], rotation[..., 0, 0])
    roll = torch.atan2(-rotation[..., 1, 2], rotation[..., 1, 1])
    return torch.rad2deg(torch.stack([pitch, roll], -1))


def rotation_matrix_double(pitch: float, roll: float) -> np.ndarray:
    """R(p, r) of one answer (degrees) as a float64 numpy 3×3 array, so that its third column is the answer's
    up vector to rounding (an answer's ``up``, the rotation a prediction reports)."""
    return rotation_matrix(
        torch.tensor(float(pitch), dtype=torch.float64), torch.tensor(float(roll), dtype=torch.float64)
    ).numpy()


def up_vector(pitch: Angle, roll: Angle) -> Tensor:
    """R(p, r)·ẑ, ``...×3``: where the world's up direction appears in the tilted camera."""
    return rotation_matrix(pitch, roll)[..., :, 2]


def up_vector_to_angles(up: Tensor, eps: float = 1e-12) -> Tensor:
    """(pitch, roll) in degrees, ``...×2``, from an up vector ``...×3`` of any positive norm.

    Inverts :func:`up_vector`: roll = −asin(u_y), pitch = atan2(u_x, u_z), unique for |p|, |r| ≤ 90°.
    """
    u = up / up.norm(dim=-1, keepdim=True).clamp_min(eps)
    ux, uy, uz = u.unbind(-1)
    horizontal = torch.sqrt((ux * ux + uz * uz).clamp_min(eps))
    roll = torch.atan2(-uy, horizontal)
    # atan2(0, 0) has no gradient; at |roll| = 90° pitch is undeterminable anyway.
    uz = torch.where(ux.abs() + uz.abs() > eps, uz, torch.full_like(uz, eps))
    pitch = torch.atan2(ux, uz)
    return torch.stack([pitch, roll], -1) * (180.0 / math.pi)


def nearest_rotation(correlation: Tensor) -> Tensor:
    """The proper rotation ``...×3×3`` maximising tr(Rᵀ·M) for a correlation ``M = Σ w·target·sourceᵀ``
    (orthogonal Procrustes / Kabsch: SVD with the reflection removed)."""
    u, _, vh = torch.linalg.svd(correlation)
    sign = torch.sign(torch.linalg.det(u @ vh))
    u = torch.cat([u[..., :2], u[..., 2:] * sign[..., None, None]], dim=-1)
    return u @ vh
