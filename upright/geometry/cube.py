"""ERP ↔ cubemap, laid out exactly as ``py360convert.e2c(img, face_w, cube_format="list")``.

Faces F, R, B, L, U, D. py360convert's cube frame has y up and z forward; a cube point (x, y, z) there is
the direction (z, x, y) in ours. Face pixels sit on ``linspace(−0.5, 0.5, face)`` (edges included), so the
outermost pixels of neighbouring faces coincide and sampling a face never needs its neighbour.
"""

from __future__ import annotations

import functools

import torch
import torch.nn.functional as F
from torch import Tensor

from upright.geometry.sphere import direction_grid, erp_directions, sample_grid_wrapped

FACES = ("F", "R", "B", "L", "U", "D")


@functools.lru_cache(maxsize=16)
def _face_directions(face: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    a = torch.linspace(-0.5, 0.5, face, device=device, dtype=torch.float64)
    row, col = torch.meshgrid(a, a, indexing="ij")  # face pixel (r, c) ↦ (a_r, a_c)
    half = torch.full_like(row, 0.5)
    # py360convert (x, y, z) of each face pixel, y up, z forward.
    xyz = torch.stack(
        [
            torch.stack([col, -row, half], -1),  # F: z = +0.5
            torch.stack([half, -row, -col], -1),  # R: x = +0.5
            torch.stack([-col, -row, -half], -1),  # B: z = −0.5
            torch.stack([-half, -row, col], -1),  # L: x = −0.5
            torch.stack([col, half, row], -1),  # U: y = +0.5
            torch.stack([col, -half, -row], -1),  # D: y = −0.5
        ]
    )  # 6×face×face×3
    return xyz[..., [2, 0, 1]].to(dtype)  # into our frame: (z, x, y)


def cube_face_directions(
    face: int, *, device: torch.device | str | None = None, dtype: torch.dtype = torch.float32
) -> Tensor:
    """Direction (not normalised) of every cube-face pixel, ``6×face×face×3``, faces F, R, B, L, U, D."""
    if face < 2:
        raise ValueError(f"cube face width must be at least 2, got {face}")
    return _face_directions(int(face), torch.device(device or "cpu"), dtype)


@functools.lru_cache(maxsize=16)
def _face_grid(h: int, w: int, face: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    """grid (1×F×6F×2) into an h×w ERP of the face strip (faces side by side)."""
    d = _face_directions(face, device, torch.float64)  # 6×F×F×3
    strip = d.permute(3, 1, 0, 2).reshape(1, 3, face * 6 * face)  # channel-first, F rows of 6F columns
    return direction_grid(strip, (face, 6 * face), h, w).to(dtype)


def erp_to_cube(erp: Tensor, face: int) -> Tensor:
    """Cubemap of an ERP image: B×C×H×W → B×6×C×face×face (one cached batched grid for all faces)."""
    if face < 2:
        raise ValueError(f"cube face width must be at least 2, got {face}")
    b, c, h, w = erp.shape
    out = sample_grid_wrapped(erp, _face_grid(h, w, int(face), erp.device, erp.dtype))  # B×C×F×6F
    return out.reshape(b, c, face, 6, face).permute(0, 3, 1, 2, 4).contiguous()


@functools.lru_cache(maxsize=16)
def _cube_grid(h: int, w: int, face: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    """grid_sample grid (1×h×w×2) into the face strip (F×6F) for every ERP pixel of an h×w image."""
    d = erp_directions(h, w, device=device, dtype=torch.float64)
    x, y, z = d[..., 1], d[..., 2], d[..., 0]  # py360convert frame
    ax, ay, az = x.abs(), y.abs(), z.abs()
    # Face index and in-face coordinates (a_c, a_r) ∈ [−0.5, 0.5], inverting `_face_directions`.
    on_x, on_y = (ax >= ay) & (ax >= az), (ay > ax) & (ay >= az)
    on_z = ~(on_x | on_y)
    index = torch.where(on_z, torch.where(z > 0, 0, 2), torch.where(on_x, torch.where(x > 0, 1, 3), 0))
    index = torch.where(on_y, torch.where(y > 0, 4, 5), index)
    major = torch.where(on_x, ax, torch.where(on_y, ay, az))
    scale = 0.5 / major
    a_c = torch.stack([x, -z, -x, z, x, x])  # per face, selected below
    a_r = torch.stack([-y, -y, -y, -y, z, -z])
    a_c = a_c.gather(0, index[None]).squeeze(0) * scale
    a_r = a_r.gather(0, index[None]).squeeze(0) * scale
    col = index * face + (a_c.clamp(-0.5, 0.5) + 0.5) * (face - 1)
    row = (a_r.clamp(-0.5, 0.5) + 0.5) * (face - 1)
    grid = torch.stack([col / (6 * face - 1) * 2 - 1, row / (face - 1) * 2 - 1], -1)
    return grid[None].to(dtype)


def cube_to_erp(cube: Tensor, h: int, w: int) -> Tensor:
    """ERP image from a cubemap: B×6×C×F×F → B×C×h×w (exact inverse mapping, one cached grid)."""
    if cube.ndim != 5 or cube.shape[1] != 6 or cube.shape[3] != cube.shape[4]:
        raise ValueError(f"cube_to_erp: cube must be B×6×C×F×F, got shape {tuple(cube.shape)}")
    b, _, c, face, _ = cube.shape
    strip = cube.permute(0, 2, 3, 1, 4).reshape(b, c, face, 6 * face)  # faces side by side
    grid = _cube_grid(int(h), int(w), face, cube.device, cube.dtype).expand(b, h, w, 2)
    return F.grid_sample(strip, grid, mode="bilinear", padding_mode="border", align_corners=True)
