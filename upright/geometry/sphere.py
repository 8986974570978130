"""ERP directions, tilting, LUTs and direction sampling (DESIGN.md §1)."""

from __future__ import annotations

import functools
import math

import torch
import torch.nn.functional as F
from torch import Tensor

from upright.geometry.rotation import Angle, angles_as_tensors, rotation_matrix

# Above this many output pixels, `correct` works in row bands so that a 4096×8192 image needs no
# multi-GB direction tensor.
MAX_PIXELS_PER_BAND = 1 << 22
_EPS = 1e-12


def _device(device: torch.device | str | None) -> torch.device:
    return torch.device("cpu") if device is None else torch.device(device)


def _row_directions(h: int, w: int, row0: int, row1: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    """Directions of rows [row0, row1) of an h×w ERP, ``(row1−row0)×w×3`` (computed in float64)."""
    i = torch.arange(row0, row1, device=device, dtype=torch.float64)
    j = torch.arange(w, device=device, dtype=torch.float64)
    lat = math.pi / 2 - (i + 0.5) / h * math.pi  # rows
    lon = (j + 0.5) / w * (2 * math.pi) - math.pi  # columns
    lat, lon = torch.meshgrid(lat, lon, indexing="ij")
    d = torch.stack([torch.cos(lat) * torch.cos(lon), torch.cos(lat) * torch.sin(lon), torch.sin(lat)], -1)
    return d.to(dtype)


@functools.lru_cache(maxsize=32)
def _cached_directions(h: int, w: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    return _row_directions(h, w, 0, h, device, dtype)


def erp_directions(
    h: int, w: int, *, device: torch.device | str | None = None, dtype: torch.dtype = torch.float32
) -> Tensor:
    """Unit direction of every ERP pixel centre, ``h×w×3`` (x at the centre column, z up).

    Cached per (h, w, device, dtype): treat the result as read-only.
    """
    if h < 1 or w < 1:
        raise ValueError(f"erp_directions: h and w must be positive, got h={h}, w={w}")
    return _cached_directions(int(h), int(w), _device(device), dtype)


def directions_to_pixels(dirs: Tensor, h: int, w: int) -> tuple[Tensor, Tensor]:
    """Fractional 0-based pixel coordinates (row i, column j) of directions ``...×3`` in an h×w ERP.

    Inverse of :func:`erp_directions`: pixel centres map to integers. j lies in [−0.5, w − 0.5] (wrapping),
    i in [−0.5, h − 0.5]. Any non-zero norm is accepted; the poles are handled without NaN gradients.
    """
    x, y, z = dirs.unbind(-1)
    rho2 = x * x + y * y
    # atan2(0, 0) and sqrt(0) have no gradient; nudge exact pole directions off the axis.
    x = torch.where(rho2 > _EPS, x, torch.full_like(x, math.sqrt(_EPS)))
    rho = torch.sqrt(x * x + y * y)
    lon = torch.atan2(y, x)
    lat = torch.atan2(z, rho)
    j = (lon + math.pi) / (2 * math.pi) * w - 0.5
    i = (math.pi / 2 - lat) / math.pi * h - 0.5
    return i, j


def _sample(erp: Tensor, dirs: Tensor) -> Tensor:
    """Bilinear samples of ``erp`` (B×C×H×W) at directions ``dirs`` (B×h×w×3 or 1×h×w×3) → B×C×h×w."""
    b, _, h, w = erp.shape
    if h < 2:
        raise ValueError(f"sampling needs an ERP at least 2 pixels high, got shape {tuple(erp.shape)}")
    i, j = directions_to_pixels(dirs, h, w)
    # One wrapped column on each side makes bilinear interpolation continuous across the ±180° seam;
    # `border` padding then clamps latitude at the poles instead of wrapping it.
    padded = torch.cat([erp[..., -1:], erp, erp[..., :1]], dim=-1)  # B×C×H×(W+2)
    grid = torch.stack([(j + 1.0) / (w + 1) * 2 - 1, i / (h - 1) * 2 - 1], dim=-1)
    if grid.shape[0] != b:
        grid = grid.expand(b, *grid.shape[1:])
    return F.grid_sample(padded, grid, mode="bilinear", padding_mode="border", align_corners=True)


def sample_directions(erp: Tensor, dirs: Tensor) -> Tensor:
    """Sample ``erp`` (B×C×H×W) at directions ``dirs`` (B×3×h×w, any norm) → B×C×h×w.

    Bilinear and pixel-centre exact; longitude wraps across the seam, latitude clamps at the poles.
    ``dirs`` with batch 1 is broadcast over the image batch.
    """
    if erp.ndim != 4:
        raise ValueError(f"sample_directions: erp must be B×C×H×W, got shape {tuple(erp.shape)}")
    if dirs.ndim != 4 or dirs.shape[1] != 3 or dirs.shape[0] not in (1, erp.shape[0]):
        raise ValueError(
            f"sample_directions: dirs must be B×3×h×w with B in (1, {erp.shape[0]}), got {tuple(dirs.shape)}"
        )
    return _sample(erp, dirs.movedim(1, -1).to(erp.dtype))


def _rotations_for(images: Tensor, pitch: Angle, roll: Angle) -> Tensor:
    """B×3×3 rotations on the device and dtype of ``images`` (B×C×H×W), angles broadcast over B."""
    p, r = angles_as_tensors(pitch, roll)
    rotation = rotation_matrix(p.to(images.device), r.to(images.device)).to(images.dtype).reshape(-1, 3, 3)
    b = images.shape[0]
    if rotation.shape[0] == 1:
        return rotation.expand(b, 3, 3)
    if rotation.shape[0] != b:
        raise ValueError(f"got {rotation.shape[0]} (pitch, roll) pairs for a batch of {b} images")
    return rotation


def tilt(upright: Tensor, pitch: Angle, roll: Angle) -> Tensor:
    """The image a camera tilted by (pitch, roll) degrees sees: ``tilted(d′) = upright(Rᵀ·d′)``.

    ``upright``: B×C×H×W; pitch, roll: float or Tensor[B]. Returns B×C×H×W.
    """
    b, _, h, w = upright.shape
    rotation = _rotations_for(upright, pitch, roll)  # B×3×3
    d = erp_directions(h, w, device=upright.device, dtype=upright.dtype)  # H×W×3
    source = (d.reshape(1, -1, 3) @ rotation).reshape(rotation.shape[0], h, w, 3)  # Rᵀ·d, row-vector form
    return _sample(upright, source)


def upright_lut(
    pitch: Angle,
    roll: Angle,
    h: int,
    w: int,
    *,
    device: torch.device | str | None = None,
    dtype: torch.dtype | None = None,
) -> Tensor:
    """LUT of the upright image: ``lut[:, :, i, j] = R·d(i, j)``, B×3×h×w, unit vectors.

    The direction in the tilted image that upright pixel (i, j) samples. Device and dtype follow the
    angle tensors unless given.
    """
    p, r = angles_as_tensors(pitch, roll)
    rotation = rotation_matrix(p, r).reshape(-1, 3, 3)
    device = rotation.device if device is None else torch.device(device)
    rotation = rotation.to(device=device, dtype=dtype or rotation.dtype)
    d = erp_directions(h, w, device=device, dtype=rotation.dtype)
    lut = d.reshape(1, -1, 3) @ rotation.transpose(1, 2)  # (R·d)ᵀ = dᵀ·Rᵀ
    return lut.reshape(-1, h, w, 3).permute(0, 3, 1, 2)


def correct(
    tilted: Tensor,
    pitch: Angle,
    roll: Angle,
    size: tuple[int, int] | None = None,
    *,
    max_pixels: int = MAX_PIXELS_PER_BAND,
) -> Tensor:
    """Angle compensation: the upright image ``upright(d) = tilted(R·d)``, at any resolution.

    ``tilted``: B×C×H×W; ``size``: output (h, w), default (H, W). Differentiable w.r.t. the image and the
    angles. Outputs above ``max_pixels`` are computed in row bands to bound memory.
    """
    b, _, height, width = tilted.shape
    h, w = size if size is not None else (height, width)
    rotation = _rotations_for(tilted, pitch, roll)  # B×3×3
    rows_per_band = max(1, max_pixels // max(w, 1))
    bands = []
    for row0 in range(0, h, rows_per_band):
        row1 = min(h, row0 + rows_per_band)
        if row0 == 0 and row1 == h:
            d = erp_directions(h, w, device=tilted.device, dtype=tilted.dtype)
        else:
            d = _row_directions(h, w, row0, row1, tilted.device, tilted.dtype)
        source = (d.reshape(1, -1, 3) @ rotation.transpose(1, 2)).reshape(-1, row1 - row0, w, 3)  # R·d
        bands.append(_sample(tilted, source))
    return bands[0] if len(bands) == 1 else torch.cat(bands, dim=2)
