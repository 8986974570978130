"""Cast shadows: how much of a light reaches surface points past the scene's solid objects.

Each occluder gives the length of the shadow ray inside it (its chord), counted from a small offset so that
a surface facing the light does not shadow itself. The light fades with the chord over a penumbra width in
metres, per point: the pixel's footprint (so a shadow edge is band-limited like the textures, and a thin
pole far away casts a faint line rather than aliased dots) plus the light's angular size times the distance
to the occluder (so shadows blur with distance, as under the sun or a ceiling panel).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from upright.synthetic._trace import Box

_OFFSET = 0.02  # metres along the shadow ray before an occluder counts (float32 hit points on 100 m scenes)
_TINY = 1e-9


@dataclass(frozen=True)
class Occluders:
    """The solid objects of a scene, in world metres (z up)."""

    boxes: Sequence[Box] = ()
    cylinders: Sequence[tuple[float, float, float, float, float]] = ()  # x, y, radius, z0, z1 (vertical)
    spheres: Sequence[tuple[float, float, float, float]] = ()  # x, y, z, radius

    def _shapes(self):
        """(kind, shape, centre x, centre y, footprint radius, top) for every occluder."""
        for b in self.boxes:
            yield "box", b, b.cx, b.cy, math.hypot(b.hx, b.hy), b.z1
        for c in self.cylinders:
            yield "cylinder", c, c[0], c[1], c[2], c[4]
        for sp in self.spheres:
            yield "sphere", sp, sp[0], sp[1], sp[3], sp[2] + sp[3]


def sun_visibility(
    points: tuple[np.ndarray, np.ndarray, np.ndarray],
    sun: np.ndarray,
    occluders: Occluders,
    blur: np.ndarray,
    spread: float = 0.01,
) -> np.ndarray:
    """Fraction in [0, 1] of a distant light in unit direction `sun` (towards it, z > 0) reaching `points`.

    `points` = (px, py, pz), N each; `blur` (N,) the penumbra width at the point (metres, e.g. half its
    pixel footprint); `spread` the penumbra growth per metre of distance to the occluder (the light's
    angular size in radians). Returns (N,) float32.
    """
    px, py, pz = points
    sx, sy, sz = (float(c) for c in sun)
    if sz <= 0:
        raise ValueError(f"sun_visibility: the sun must be above the horizon, got direction {tuple(sun)}")
    flat = math.hypot(sx, sy)
    ux, uy = (sx / flat, sy / flat) if flat > _TINY else (1.0, 0.0)
    cot = flat / sz
    vis = np.ones(px.shape, np.float32)
    for kind, shape, cx, cy, radius, top in occluders._shapes():
        # Cull in the plane: the ray climbs towards the sun, so only points below the top, within the
        # occluder's footprint swept away from the sun, can be shadowed by it.
        ax, ay = cx - px, cy - py
        along = ax * ux + ay * uy
        across = ay * ux - ax * uy
        near = (pz < top) & (np.abs(across) <= radius) & (along >= -radius) & (along <= (top - pz) * cot + radius)
        idx = np.flatnonzero(near)
        if idx.size == 0:
            continue
        q = (px[idx], py[idx], pz[idx])
        entry, chord = _CHORDS[kind](shape, q, (sx, sy, sz))
        width = blur[idx] + spread * entry
        vis[idx] *= np.clip(1 - chord / (2 * width), 0, 1)
    return vis


def point_visibility(
    points: tuple[np.ndarray, np.ndarray, np.ndarray],
    light: tuple[float, float, float],
    occluders: Occluders,
    blur: np.ndarray,
    size: float,
) -> np.ndarray:
    """Fraction in [0, 1] of a light of half size `size` (metres) at `light` reaching `points` (N each).

    The penumbra grows as size · (distance to the occluder) / (its distance to the light). Returns (N,)
    float32.
    """
    px, py, pz = points
    lx, ly, lz = light
    ex, ey, ez = lx - px, ly - py, lz - pz
    dist = np.sqrt(ex * ex + ey * ey + ez * ez) + np.float32(_TINY)
    vis = np.ones(px.shape, np.float32)
    for kind, shape, cx, cy, radius, top in occluders._shapes():
        if lz >= top:
            # The segment to a light above the occluder's top clears it once above that top: only points
            # below the top whose segment, up to that height, passes over the occluder's footprint.
            below = np.flatnonzero(pz < top)
            frac = (top - pz[below]) / np.maximum(ez[below], _TINY)
            sx, sy = ex[below] * frac, ey[below] * frac
            wx, wy = cx - px[below], cy - py[below]
            along = np.clip((wx * sx + wy * sy) / np.maximum(sx * sx + sy * sy, _TINY), 0, 1)
            miss_x, miss_y = wx - along * sx, wy - along * sy
            idx = below[miss_x * miss_x + miss_y * miss_y <= radius * radius]
        else:
            idx = np.arange(px.size)
        if idx.size == 0:
            continue
        d = dist[idx]
        entry, chord = _CHORDS[kind](shape, (px[idx], py[idx], pz[idx]), (ex[idx] / d, ey[idx] / d, ez[idx] / d), d)
        width = blur[idx] + size * entry / np.maximum(d - entry, 0.1)
        vis[idx] *= np.clip(1 - chord / (2 * width), 0, 1)
    return vis


def _interval(t0: np.ndarray, t1: np.ndarray, tmax) -> tuple[np.ndarray, np.ndarray]:
    """(entry, chord) of the ray interval [t0, t1] clipped to [offset, tmax]."""
    entry = np.maximum(t0, _OFFSET)
    chord = np.maximum(np.minimum(t1, tmax) - entry, 0)
    return entry, chord


def _nonzero(d):
    """`d` moved off zero by a negligible amount (keeps the slab maths finite)."""
    return d + np.copysign(_TINY, d)


def _box_chord(box: Box, q, d, tmax=np.inf):
    px, py, pz = q
    dx, dy, dz = d
    c, s = math.cos(box.angle), math.sin(box.angle)
    rx, ry = px - box.cx, py - box.cy
    lx, ly = c * rx + s * ry, -s * rx + c * ry
    ldx, ldy = c * dx + s * dy, -s * dx + c * dy
    t0, t1 = -np.inf, np.inf
    for o, v, lo, hi in ((lx, ldx, -box.hx, box.hx), (ly, ldy, -box.hy, box.hy), (pz, dz, box.z0, box.z1)):
        inv = 1 / _nonzero(v)
        a, b = (lo - o) * inv, (hi - o) * inv
        t0, t1 = np.maximum(t0, np.minimum(a, b)), np.minimum(t1, np.maximum(a, b))
    return _interval(t0, t1, tmax)


def _cylinder_chord(cyl, q, d, tmax=np.inf):
    x, y, r, z0, z1 = cyl
    px, py, pz = q
    dx, dy, dz = d
    rx, ry = px - x, py - y
    a = np.maximum(dx * dx + dy * dy, _TINY)
    b = rx * dx + ry * dy
    disc = np.maximum(b * b - a * (rx * rx + ry * ry - r * r), 0)
    root = np.sqrt(disc)
    t0, t1 = (-b - root) / a, (-b + root) / a
    inv = 1 / _nonzero(dz)
    za, zb = (z0 - pz) * inv, (z1 - pz) * inv
    return _interval(np.maximum(t0, np.minimum(za, zb)), np.minimum(t1, np.maximum(za, zb)), tmax)


def _sphere_chord(sphere, q, d, tmax=np.inf):
    x, y, z, r = sphere
    px, py, pz = q
    dx, dy, dz = d
    rx, ry, rz = px - x, py - y, pz - z
    b = rx * dx + ry * dy + rz * dz
    disc = b * b - (rx * rx + ry * ry + rz * rz - r * r)
    root = np.sqrt(np.maximum(disc, 0))
    # A miss gives the empty interval [-b, -b].
    return _interval(-b - root, -b + root, tmax)


_CHORDS = {"box": _box_chord, "cylinder": _cylinder_chord, "sphere": _sphere_chord}
