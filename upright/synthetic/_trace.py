"""Vectorised ray casting of an ERP camera against analytic primitives into a G-buffer.

Conventions: world frame in metres, z up. Pixel directions are `upright.geometry.erp_directions` (x at the
image centre column, y at longitude +90°, z up) rotated about z by the scene's yaw, so the centre column
looks along world azimuth `yaw` and the camera stays upright (the renders are the *upright* panoramas).
Every primitive keeps the nearest hit per pixel, restricted to the image window its bounds can cover, so
a distant pole costs a few columns instead of the whole frame.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

Slices = list[tuple[slice, slice]]
TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class Grid:
    """Unit pixel directions of an H×2H ERP image (image frame), as three read-only H×W float32 arrays."""

    dx: np.ndarray
    dy: np.ndarray
    dz: np.ndarray
    lat_first: float  # latitude of row 0 (radians); rows are uniformly spaced by -lat_step
    lat_step: float
    lon_first: float  # longitude of column 0 (radians); columns are uniformly spaced by +lon_step
    lon_step: float


@functools.lru_cache(maxsize=8)
def direction_grid(height: int) -> Grid:
    """The pixel directions of section 1 of docs/conventions.md, from `upright.geometry` (cached per height)."""
    import torch

    from upright.geometry import erp_directions

    with torch.no_grad():
        dirs = erp_directions(height, 2 * height).to(torch.float32).numpy()
    dx, dy, dz = (np.ascontiguousarray(dirs[..., k]) for k in range(3))
    for arr in (dx, dy, dz):
        arr.setflags(write=False)
    lat = np.arcsin(np.clip(dz[:, 0].astype(np.float64), -1, 1))
    lon = np.arctan2(dy[0].astype(np.float64), dx[0].astype(np.float64))
    return Grid(dx, dy, dz, float(lat[0]), float(lat[0] - lat[1]), float(lon[0]), float(lon[1] - lon[0]))


class Frame:
    """The world-frame ray directions of one render: the cached grid turned by `yaw` about z."""

    def __init__(self, height: int, yaw: float) -> None:
        grid = direction_grid(height)
        c, s = np.float32(math.cos(yaw)), np.float32(math.sin(yaw))
        self.grid = grid
        self.yaw = yaw
        self.h, self.w = grid.dx.shape
        self.dx = c * grid.dx - s * grid.dy
        self.dy = s * grid.dx + c * grid.dy
        self.dz = grid.dz
        self.pixel = grid.lat_step  # angular size of a pixel (radians), for texture footprints

    def window(self, az_lo: float, az_hi: float, lat_lo: float, lat_hi: float) -> Slices:
        """Row/column slices (one or two, split at the ±180° seam) covering a world azimuth/latitude box."""
        g = self.grid
        r0 = max(math.floor((g.lat_first - lat_hi) / g.lat_step) - 1, 0)
        r1 = min(math.ceil((g.lat_first - lat_lo) / g.lat_step) + 2, self.h)
        if r1 <= r0:
            return []
        rows = slice(r0, r1)
        if az_hi - az_lo >= TWO_PI - 4 * g.lon_step:
            return [(rows, slice(0, self.w))]
        lo = (az_lo - self.yaw - g.lon_first) % TWO_PI / g.lon_step  # fractional column, in [0, W)
        c0 = math.floor(lo) - 1
        c1 = math.ceil(lo + (az_hi - az_lo) / g.lon_step) + 2
        if c1 - c0 >= self.w:
            return [(rows, slice(0, self.w))]
        pieces = []
        for a, b in ((c0, c1), (c0 - self.w, c1 - self.w), (c0 + self.w, c1 + self.w)):
            a, b = max(a, 0), min(b, self.w)
            if b > a:
                pieces.append((rows, slice(a, b)))
        return pieces


class GBuffer:
    """Per-pixel nearest hit: distance t (inf = nothing), material, object id, normal, surface (u, v)."""

    FIELDS = ("t", "mat", "obj", "nx", "ny", "nz", "u", "v")

    def __init__(self, h: int, w: int) -> None:
        self.t = np.full((h, w), np.inf, np.float32)
        self.mat = np.zeros((h, w), np.uint8)
        self.obj = np.zeros((h, w), np.int16)
        self.nx, self.ny, self.nz, self.u, self.v = (np.zeros((h, w), np.float32) for _ in range(5))

    def write(self, win: tuple[slice, slice], hit: np.ndarray, **values: np.ndarray | float) -> None:
        """Store `values` (arrays over the hit pixels, or scalars) where `hit` is set inside `win`."""
        for name, value in values.items():
            getattr(self, name)[win][hit] = value


@dataclass
class Surface:
    """The G-buffer fields, hit point and footprint of a set of pixels (flat indices `idx`)."""

    idx: np.ndarray
    t: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    dz: np.ndarray
    px: np.ndarray
    py: np.ndarray
    pz: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    nz: np.ndarray
    u: np.ndarray
    v: np.ndarray
    obj: np.ndarray
    footprint: np.ndarray  # metres on the surface covered by one pixel


def surface(frame: Frame, gb: GBuffer, origin: tuple[float, float, float], mat: int) -> Surface | None:
    """Gather the pixels of material `mat` (None when there are none)."""
    idx = np.flatnonzero(gb.mat.ravel() == mat)
    if idx.size == 0:
        return None
    t = gb.t.ravel()[idx]
    dx, dy, dz = (a.ravel()[idx] for a in (frame.dx, frame.dy, frame.dz))
    nx, ny, nz = (a.ravel()[idx] for a in (gb.nx, gb.ny, gb.nz))
    ox, oy, oz = origin
    # Grazing views stretch the footprint; the clamp keeps far floors from blurring to nothing too early.
    cos_incidence = np.maximum(np.abs(dx * nx + dy * ny + dz * nz), 0.2)
    return Surface(
        idx=idx,
        t=t,
        dx=dx,
        dy=dy,
        dz=dz,
        px=ox + t * dx,
        py=oy + t * dy,
        pz=oz + t * dz,
        nx=nx,
        ny=ny,
        nz=nz,
        u=gb.u.ravel()[idx],
        v=gb.v.ravel()[idx],
        obj=gb.obj.ravel()[idx],
        footprint=t * np.float32(frame.pixel) / cos_incidence,
    )


def _lat_range(oz: float, z0: float, z1: float, dmin: float, dmax: float) -> tuple[float, float]:
    """Latitude interval of a vertical extent [z0, z1] seen at horizontal distances in [dmin, dmax]."""
    hi = math.atan2(z1 - oz, dmin if z1 > oz else dmax)
    lo = math.atan2(z0 - oz, dmin if z0 < oz else dmax)
    return lo, hi


def _az_range(ox: float, oy: float, xs: np.ndarray, ys: np.ndarray) -> tuple[float, float]:
    """Azimuth interval of a convex footprint with corners (xs, ys) that does not contain the camera."""
    az = np.arctan2(ys - oy, xs - ox)
    ref = az[0]
    rel = (az - ref + math.pi) % TWO_PI - math.pi
    return float(ref + rel.min()), float(ref + rel.max())


@dataclass(frozen=True)
class Box:
    """A box standing upright: centre (cx, cy), half sizes (hx, hy), z in [z0, z1], turned by `angle` (rad)."""

    cx: float
    cy: float
    hx: float
    hy: float
    z0: float
    z1: float
    angle: float = 0.0

    def contains_xy(self, x: float, y: float, margin: float = 0.0) -> bool:
        lx, ly = self.local(x, y)
        return abs(lx) < self.hx + margin and abs(ly) < self.hy + margin

    def local(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.angle), math.sin(self.angle)
        rx, ry = x - self.cx, y - self.cy
        return c * rx + s * ry, -s * rx + c * ry

    def corners(self) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(self.angle), math.sin(self.angle)
        lx = np.array([-1, 1, 1, -1]) * self.hx
        ly = np.array([-1, -1, 1, 1]) * self.hy
        return self.cx + c * lx - s * ly, self.cy + s * lx + c * ly


def trace_room(frame: Frame, gb: GBuffer, origin: tuple[float, float, float], size, mats) -> None:
    """The inside of the box [0, sx]×[0, sy]×[0, sz] seen from `origin` inside it (covers every pixel).

    Walls get obj 0..3 (x=0, x=sx, y=0, y=sy), u along the wall, v = height; floor and ceiling u = x, v = y.
    `mats` = (wall, floor, ceiling) material ids.
    """
    ox, oy, oz = origin
    sx, sy, sz = size
    dx, dy, dz = frame.dx, frame.dy, frame.dz
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, np.float32(sx - ox), np.float32(ox)) / np.abs(dx)
        ty = np.where(dy > 0, np.float32(sy - oy), np.float32(oy)) / np.abs(dy)
        tz = np.where(dz > 0, np.float32(sz - oz), np.float32(oz)) / np.abs(dz)
    on_x = (tx <= ty) & (tx <= tz)
    on_y = (ty < tx) & (ty <= tz)
    on_z = ~(on_x | on_y)
    t = np.minimum(np.minimum(tx, ty), tz)
    px, py = ox + t * dx, oy + t * dy
    wall_mat, floor_mat, ceil_mat = mats
    gb.t[...] = t
    gb.mat[...] = np.where(on_z, np.where(dz > 0, np.uint8(ceil_mat), np.uint8(floor_mat)), np.uint8(wall_mat))
    gb.obj[...] = np.where(on_x, (dx > 0).astype(np.int16), 2 + (dy > 0).astype(np.int16))
    # Normals point back into the room, against the ray.
    np.multiply(on_x, -np.sign(dx), out=gb.nx)
    np.multiply(on_y, -np.sign(dy), out=gb.ny)
    np.multiply(on_z, -np.sign(dz), out=gb.nz)
    gb.u[...] = np.where(on_x, py, px)
    gb.v[...] = np.where(on_z, py, oz + t * dz)


def trace_ground(frame: Frame, gb: GBuffer, origin: tuple[float, float, float], mat: int) -> None:
    """The plane z = 0 below the camera; u, v = world x, y. Its horizon is exactly latitude 0.

    The camera is upright, so the ground is every row below the equator: plain slices, no masks.
    """
    ox, oy, oz = origin
    below = np.flatnonzero(frame.dz[:, 0] < 0)
    if below.size == 0:
        return
    rows = slice(int(below[0]), frame.h)
    t = np.float32(-oz) / frame.dz[rows]
    gb.t[rows] = t
    gb.mat[rows] = mat
    gb.obj[rows] = 0
    gb.nx[rows] = 0
    gb.ny[rows] = 0
    gb.nz[rows] = 1
    gb.u[rows] = ox + t * frame.dx[rows]
    gb.v[rows] = oy + t * frame.dy[rows]


def trace_box(frame: Frame, gb: GBuffer, origin: tuple[float, float, float], box: Box, mat: int, obj: int) -> None:
    """The outside of `box` (the camera must be outside it). u runs along each side face, v = height;
    on the top/bottom faces u, v are box-local x, y."""
    ox, oy, oz = origin
    if box.contains_xy(ox, oy):
        raise ValueError(f"camera at ({ox:.2f}, {oy:.2f}) is inside box {box}")
    xs, ys = box.corners()
    az_lo, az_hi = _az_range(ox, oy, xs, ys)
    lx, ly = box.local(ox, oy)
    dmin = math.hypot(max(abs(lx) - box.hx, 0.0), max(abs(ly) - box.hy, 0.0))
    dmax = float(np.hypot(xs - ox, ys - oy).max())
    lat_lo, lat_hi = _lat_range(oz, box.z0, box.z1, dmin, dmax)
    c, s = np.float32(math.cos(box.angle)), np.float32(math.sin(box.angle))
    for win in frame.window(az_lo, az_hi, lat_lo, lat_hi):
        dx, dy, dz = frame.dx[win], frame.dy[win], frame.dz[win]
        if box.angle:
            dx, dy = c * dx + s * dy, -s * dx + c * dy
        with np.errstate(divide="ignore", invalid="ignore"):
            near, far = [], []
            for o, d, lo, hi in ((lx, dx, -box.hx, box.hx), (ly, dy, -box.hy, box.hy), (oz, dz, box.z0, box.z1)):
                inv = 1 / d
                t0, t1 = (lo - o) * inv, (hi - o) * inv
                near.append(np.minimum(t0, t1))
                far.append(np.maximum(t0, t1))
            tnear = np.maximum(np.maximum(near[0], near[1]), near[2])
            tfar = np.minimum(np.minimum(far[0], far[1]), far[2])
            hit = (tnear <= tfar) & (tnear > 0) & (tnear < gb.t[win])
        if not hit.any():
            continue
        t = tnear[hit]
        ldx, ldy, ldz = dx[hit], dy[hit], dz[hit]
        on_x = near[0][hit] >= t
        on_y = ~on_x & (near[1][hit] >= t)
        on_z = ~(on_x | on_y)
        hx_l, hy_l, hz = lx + t * ldx, ly + t * ldy, oz + t * ldz
        # Local normal points back at the camera along the axis of the face that was hit.
        nlx = np.where(on_x, -np.sign(ldx), 0).astype(np.float32)
        nly = np.where(on_y, -np.sign(ldy), 0).astype(np.float32)
        nlz = np.where(on_z, -np.sign(ldz), 0).astype(np.float32)
        gb.write(
            win,
            hit,
            t=t,
            mat=mat,
            obj=obj,
            nx=c * nlx - s * nly,
            ny=s * nlx + c * nly,
            nz=nlz,
            u=np.where(on_x, hy_l + box.hy, np.where(on_y, hx_l + box.hx, hx_l)),
            v=np.where(on_z, hy_l, hz),
        )


def trace_cylinder(
    frame: Frame,
    gb: GBuffer,
    origin: tuple[float, float, float],
    centre: tuple[float, float],
    radius: float,
    z0: float,
    z1: float,
    mat: int,
    obj: int,
) -> None:
    """The side of a vertical cylinder (no caps: callers keep the top above the camera or hidden).
    u = arc length around the axis, v = height."""
    ox, oy, oz = origin
    rx, ry = ox - centre[0], oy - centre[1]
    dist = math.hypot(rx, ry)
    if dist <= radius:
        raise ValueError(f"camera is inside the cylinder at {centre}")
    az = math.atan2(-ry, -rx)
    half = math.asin(radius / dist)
    lat_lo, lat_hi = _lat_range(oz, z0, z1, dist - radius, dist + radius)
    cc = np.float32(dist * dist - radius * radius)
    for win in frame.window(az - half, az + half, lat_lo, lat_hi):
        dx, dy, dz = frame.dx[win], frame.dy[win], frame.dz[win]
        a = dx * dx + dy * dy
        b = rx * dx + ry * dy
        disc = b * b - a * cc
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (-b - np.sqrt(disc)) / a
            z = oz + t * dz
            hit = (disc > 0) & (t > 0) & (z >= z0) & (z <= z1) & (t < gb.t[win])
        if not hit.any():
            continue
        t = t[hit]
        nx = (rx + t * dx[hit]) / radius
        ny = (ry + t * dy[hit]) / radius
        gb.write(win, hit, t=t, mat=mat, obj=obj, nx=nx, ny=ny, nz=0.0, u=np.arctan2(ny, nx) * radius, v=z[hit])


def trace_sphere(
    frame: Frame,
    gb: GBuffer,
    origin: tuple[float, float, float],
    centre: tuple[float, float, float],
    radius: float,
    mat: int,
    obj: int,
) -> None:
    """The outside of a sphere; u, v are tilted world coordinates (for solid-looking noise)."""
    ox, oy, oz = origin
    rx, ry, rz = ox - centre[0], oy - centre[1], oz - centre[2]
    dist = math.sqrt(rx * rx + ry * ry + rz * rz)
    dxy = math.hypot(rx, ry)
    if dxy <= radius:
        raise ValueError(f"camera is below or inside the sphere at {centre}")
    az = math.atan2(-ry, -rx)
    half = math.asin(radius / dxy)
    lat = math.atan2(-rz, dxy)
    ang = math.asin(min(radius / dist, 1.0))
    cc = np.float32(dist * dist - radius * radius)
    for win in frame.window(az - half, az + half, lat - ang, lat + ang):
        dx, dy, dz = frame.dx[win], frame.dy[win], frame.dz[win]
        b = rx * dx + ry * dy + rz * dz
        disc = b * b - cc
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(disc)
            hit = (disc > 0) & (t > 0) & (t < gb.t[win])
        if not hit.any():
            continue
        t = t[hit]
        px, py, pz = ox + t * dx[hit], oy + t * dy[hit], oz + t * dz[hit]
        gb.write(
            win,
            hit,
            t=t,
            mat=mat,
            obj=obj,
            nx=(px - centre[0]) / radius,
            ny=(py - centre[1]) / radius,
            nz=(pz - centre[2]) / radius,
            u=px + 0.6 * pz,
            v=py - 0.4 * pz,
        )
