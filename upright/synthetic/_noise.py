"""Cheap band-limited procedural textures evaluated at surface coordinates (metres).

Every pattern takes a per-pixel *footprint*: the size of the pixel's cone on the surface, in the pattern's
own units. Detail finer than the footprint fades to its mean instead of aliasing, so a render at height 64
looks like a downscaled render at height 512 (resolution independence) without supersampling.
"""

from __future__ import annotations

import numpy as np

GRID = 64  # side of the periodic random lattice behind value noise (a power of two: wrap with a mask)
_MASK = GRID - 1
_ROW = GRID + 1  # the stored lattice is padded by one wrapped row and column


def make_grid(rng: np.random.Generator) -> np.ndarray:
    """A GRID×GRID lattice of uniform values in [-1, 1] (float32), padded to (GRID+1)² and flattened.

    The padding repeats the first row and column, so the four corners of cell (i, j) are at flat offsets
    0, 1, GRID+1, GRID+2 from i·(GRID+1) + j: `value_noise` gathers them through shifted views.
    """
    lattice = rng.random((GRID, GRID), dtype=np.float32) * 2 - 1
    return np.pad(lattice, ((0, 1), (0, 1)), mode="wrap").ravel()


def fade(ratio: np.ndarray) -> np.ndarray:
    """Weight of a detail whose wavelength is 1/ratio footprints: 1 below 1/4, 0 above 3/4."""
    return np.clip(1.5 - 2 * ratio, 0, 1)


def _cell(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Wrapped lattice index and smoothstep fraction of coordinate x."""
    f = np.floor(x)
    s = x - f
    t = 3 - 2 * s
    s *= s
    s *= t
    i = f.astype(np.int32)
    i &= _MASK
    return i, s


def value_noise(u: np.ndarray, v: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Smooth (C1) value noise in [-1, 1], period GRID along both coordinates, wavelength ~1."""
    iu, su = _cell(u)
    idx, sv = _cell(v)
    idx *= _ROW
    idx += iu
    a = grid.take(idx)
    b = grid[1:].take(idx)
    c = grid[_ROW:].take(idx)
    d = grid[_ROW + 1 :].take(idx)
    b -= a
    b *= su
    b += a
    d -= c
    d *= su
    d += c
    d -= b
    d *= sv
    d += b
    return d


def fbm(
    u: np.ndarray,
    v: np.ndarray,
    grid: np.ndarray,
    footprint: np.ndarray,
    *,
    octaves: int = 3,
    gain: float = 0.5,
) -> np.ndarray:
    """Fractal value noise (roughly in [-1, 1]); octaves finer than `footprint` (same units) fade out.

    An octave is evaluated only on the pixels where it is not faded out (most of a far floor or the
    horizon band for the fine octaves), which is where the time goes.
    """
    footprint = np.broadcast_to(np.asarray(footprint, np.float32), u.shape)
    out = np.zeros_like(u)
    norm = sum(gain**k for k in range(octaves))
    freq, amp = 1.0, 1.0
    for k in range(octaves):
        weight = fade(footprint * freq)
        live = np.flatnonzero(weight)
        if live.size == 0:
            break
        # Offsetting each octave decorrelates it from the others while sharing one lattice.
        du, dv = 17.3 * k, -9.1 * k
        if live.size > 0.8 * u.size:
            out += (amp * weight) * value_noise(u * freq + du, v * freq + dv, grid)
        else:
            out[live] += (amp * weight[live]) * value_noise(u[live] * freq + du, v[live] * freq + dv, grid)
        freq *= 2.03
        amp *= gain
    return out / norm


def _overlap(x: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """Fraction of the pixel footprint [x − f/2, x + f/2] inside [lo, hi] (an exact box filter)."""
    half = 0.5 * np.maximum(footprint, 1e-4)
    inside = np.minimum(x + half, hi) - np.maximum(x - half, lo)
    return np.clip(inside / (2 * half), 0, 1)


def lines(x: np.ndarray, period: float | np.ndarray, width: float | np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """Coverage in [0, 1] of lines of `width` centred on multiples of `period`, box-filtered.

    A line thinner than the footprint gets its true coverage (width/footprint), not a pixel-wide smear; far
    away (footprint ≳ period) the pattern becomes its mean coverage width/period.
    """
    dist = np.abs(x - period * np.round(x / period))
    near = _overlap(dist, -0.5 * width, 0.5 * width, footprint)
    far = np.clip(2 * footprint / period - 0.5, 0, 1)
    return near + (width / period - near) * far


def box(x: np.ndarray, lo: float, hi: float, footprint: np.ndarray) -> np.ndarray:
    """Anti-aliased indicator of lo ≤ x ≤ hi (box-filtered coverage in [0, 1])."""
    return _overlap(x, lo, hi, footprint)


def cell_value(u: np.ndarray, v: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A constant random value in [-1, 1] per unit cell (tile, plank, brick)."""
    iu = np.floor(u).astype(np.int32) & _MASK
    iv = np.floor(v).astype(np.int32) & _MASK
    return grid.take(iv * _ROW + iu)
