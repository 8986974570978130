"""The authors' released data conventions, converted to ours (docs/conventions.md §1, official_code_facts.md §1).

Their sphere grid puts longitude 0 at the LEFT edge and samples 1-based pixel positions with π = 3.1416:
θ_i = i·π/H (colatitude, i = 1..H), φ_j = j·2π/W (j = 1..W), s = (sin θ cos φ, sin θ sin φ, cos θ).
Their frame is ours turned by 180° about z, S = diag(−1, −1, 1), so their rotation Rx(r)·Ry(p) is
S·R(p, r)ᵀ·S in ours, their LUT holds S·R(p, r)·d, and their (pitch, roll) labels carry over unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from upright.data.io import PanoramaError
from upright.geometry import nearest_rotation, rotation_to_angles

OFFICIAL_PI = 3.1416
FRAME_FLIP = np.diag([-1.0, -1.0, 1.0])  # S: their frame ↔ ours
# A LUT that is not a rotation of the sphere grid (wrong file, wrong key) fits worse than this (RMS).
MAX_FIT_RESIDUAL = 0.05


def official_sphere_grid(h: int, w: int) -> np.ndarray:
    """Their ``pre_rota`` grid, h×w×3 float64, in their own frame."""
    theta = np.arange(1, h + 1) * OFFICIAL_PI / h
    phi = np.arange(1, w + 1) * 2 * OFFICIAL_PI / w
    theta, phi = np.meshgrid(theta, phi, indexing="ij")
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], -1)


def official_lut_rotation(lut: np.ndarray, *, source: str = "LUT") -> np.ndarray:
    """The rotation R (ours, 3×3) whose LUT ``R·d`` the authors' H×W×3 LUT encodes.

    Fits their LUT ≈ M·s over the whole grid (Kabsch), then R = S·M·S. Raises :class:`PanoramaError`
    naming ``source`` when the array is not a LUT of a rotation.
    """
    if lut.ndim != 3 or lut.shape[2] != 3:
        raise PanoramaError(f"{source}: LUT must be H×W×3, got shape {lut.shape}")
    grid = official_sphere_grid(lut.shape[0], lut.shape[1]).reshape(-1, 3)
    values = lut.reshape(-1, 3).astype(np.float64)
    m = nearest_rotation(torch.from_numpy(values.T @ grid)).numpy()  # their LUT ≈ M·s (Kabsch)
    residual = float(np.sqrt(((grid @ m.T - values) ** 2).sum(1).mean()))
    if residual > MAX_FIT_RESIDUAL:
        raise PanoramaError(f"{source}: not a rotation LUT (RMS fit residual {residual:.3f})")
    return FRAME_FLIP @ m @ FRAME_FLIP


def official_lut_angles(lut: np.ndarray, *, source: str = "LUT") -> tuple[float, float]:
    """(pitch, roll) in degrees, our convention, of an authors' LUT array (H×W×3)."""
    rotation = torch.from_numpy(official_lut_rotation(lut, source=source))
    pitch, roll = rotation_to_angles(rotation).tolist()
    return pitch, roll


def load_official_lut(path: str | Path) -> np.ndarray:
    """Read the ``LUT`` array (H×W×3) of one of the authors' ``.mat`` files."""
    from scipy.io import loadmat

    path = Path(path)
    try:
        content = loadmat(str(path))
    except (OSError, ValueError) as error:
        raise PanoramaError(f"{path}: cannot read .mat file ({error})") from error
    if "LUT" not in content:
        raise PanoramaError(f"{path}: no 'LUT' variable (has {sorted(k for k in content if not k.startswith('__'))})")
    return np.asarray(content["LUT"])
