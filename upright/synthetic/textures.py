"""Surface textures cut from real upright panoramas, for the procedural scenes of :func:`upright.synthetic.render`.

A :class:`TextureBank` holds two kinds of rectified patches, both cut from UPRIGHT panoramas through
:func:`upright.geometry.sample_directions` (so they follow docs/conventions.md §1):

* ``walls``: a square of a vertical plane one unit in front of the camera, ±``WALL_HALF`` units wide and high
  around the horizon, in a random direction: facades, room walls, doors and shelves, with their verticals
  vertical and their horizontals horizontal.
* ``grounds``: a square of the floor plane one unit below the camera, centred ``GROUND_DISTANCE`` units away:
  tiles, planks, carpet, asphalt, grass or gravel, seen from above (the nadir itself, where the tripod or the
  photographer is, stays out of it).

A patch is stored as a mip pyramid of linear RGB (levels halve the side down to 1×1), so that a surface samples
it band-limited by its pixel footprint exactly like the procedural patterns of ``_noise``: a far wall gets the
patch's mean colour instead of aliasing. Patches repeat mirrored, so their tiling has no seams (a seam would be
a straight line that is not in the scene).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from upright.geometry import sample_directions

WALL_HALF = 0.6  # the wall patch spans ±31° around its centre direction, in both axes
GROUND_DISTANCE = 1.6  # the ground patch is centred 32° below the horizon ...
GROUND_HALF = 0.8  # ... and spans 51° to 23° below it along its centre line
WALL_METRES = 3.0  # world size assigned to a patch: a wall 2.5 m away, the ground under a camera 1.5 m high
GROUND_METRES = 2.4


@dataclass(frozen=True)
class Texture:
    """One patch: ``levels[k]`` is its (S/2^k)×(S/2^k)×3 float32 linear RGB mip level; ``metres`` its side in
    world units."""

    levels: tuple[np.ndarray, ...]
    metres: float

    @property
    def mean(self) -> np.ndarray:
        """Mean linear RGB (3,)."""
        return self.levels[-1][0, 0]

    def sample(self, u: np.ndarray, v: np.ndarray, footprint: np.ndarray) -> np.ndarray:
        """Linear RGB N×3 at surface coordinates ``u``, ``v`` (metres, N) with pixel footprints ``footprint``
        (metres, N): trilinear between the two mip levels that bracket the footprint, mirrored repeat."""
        side = self.levels[0].shape[0]
        texel = self.metres / side
        level = np.clip(np.log2(np.maximum(footprint, 1e-12) / texel), 0, len(self.levels) - 1)
        lower = np.floor(level).astype(np.int64)
        out = np.empty((u.size, 3), np.float32)
        s, t = u / self.metres, v / self.metres
        for k in np.unique(lower):
            at = np.flatnonzero(lower == k)
            frac = (level[at] - k).astype(np.float32)[:, None]
            fine = _bilinear_mirrored(self.levels[k], s[at], t[at])
            coarse = _bilinear_mirrored(self.levels[min(int(k) + 1, len(self.levels) - 1)], s[at], t[at])
            out[at] = fine + (coarse - fine) * frac
        return out


def _bilinear_mirrored(image: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Bilinear samples of an S×S×3 ``image`` at patch coordinates (s, t) (1 = one patch side; t up), the patch
    repeated mirrored: coordinates 1..2 read it backwards, with period 2."""
    side = image.shape[0]

    def reflect(i: np.ndarray) -> np.ndarray:
        i = i % (2 * side)
        return np.where(i < side, i, 2 * side - 1 - i)

    def texel_index(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Mirrored repeat in texel units: a period of 2·side texels, the second half reflected.
        p = np.mod(x * side - 0.5, 2 * side)
        i0 = np.floor(p)
        frac = (p - i0).astype(np.float32)
        i0 = i0.astype(np.int64)
        return reflect(i0), reflect(i0 + 1), frac

    c0, c1, fc = texel_index(s)
    r0, r1, fr = texel_index(t)
    # Row 0 of the stored patch is its top: t grows upwards.
    r0, r1 = side - 1 - r0, side - 1 - r1
    top = image[r0, c0] + (image[r0, c1] - image[r0, c0]) * fc[:, None]
    bottom = image[r1, c0] + (image[r1, c1] - image[r1, c0]) * fc[:, None]
    return top + (bottom - top) * fr[:, None]


def _pyramid(patch: np.ndarray) -> tuple[np.ndarray, ...]:
    """Mip levels of an S×S×3 patch (S a power of two), each the 2×2 box mean of the one before."""
    levels = [patch.astype(np.float32)]
    while levels[-1].shape[0] > 1:
        p = levels[-1]
        levels.append(0.25 * (p[0::2, 0::2] + p[1::2, 0::2] + p[0::2, 1::2] + p[1::2, 1::2]))
    return tuple(levels)


def _patch_directions(kind: str, yaw: float, side: int) -> torch.Tensor:
    """Directions 1×3×side×side of a wall or ground patch centred at longitude ``yaw`` (radians); row 0 is
    the patch's top (walls) or its far edge (grounds), column 0 its left."""
    a = (torch.arange(side, dtype=torch.float64) + 0.5) / side * 2 - 1  # −1 … 1 across the patch
    rows, cols = torch.meshgrid(-a, a, indexing="ij")  # rows: +1 at the top
    forward = torch.tensor([math.cos(yaw), math.sin(yaw), 0.0], dtype=torch.float64)
    # Longitude grows to the right in the ERP image, so the patch's columns run along it: not mirrored.
    across = torch.tensor([-math.sin(yaw), math.cos(yaw), 0.0], dtype=torch.float64)
    up = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    if kind == "wall":
        # The plane d·forward = 1, its rows along z.
        d = forward + WALL_HALF * (cols[..., None] * across + rows[..., None] * up)
    else:
        # The plane z = −1, seen looking along `forward`: far edge at the top of the patch.
        along = GROUND_DISTANCE + GROUND_HALF * rows
        d = along[..., None] * forward + GROUND_HALF * cols[..., None] * across - up
    return d.permute(2, 0, 1).unsqueeze(0).float()


def _linear(image: np.ndarray) -> np.ndarray:
    """uint8 sRGB-ish H×W×3 → float32 scene radiance in [0, 1] (the renderer's tone curve is linear below 0.8)."""
    return image.astype(np.float32) / 255.0


class TextureBank:
    """Wall and ground patches cut from real upright panoramas (see the module docstring).

    Args:
        walls: wall :class:`Texture` s (may be empty).
        grounds: ground :class:`Texture` s (may be empty).
    """

    def __init__(self, walls: Sequence[Texture], grounds: Sequence[Texture]) -> None:
        self.walls, self.grounds = tuple(walls), tuple(grounds)

    def __len__(self) -> int:
        return len(self.walls) + len(self.grounds)

    def __repr__(self) -> str:
        return f"TextureBank(walls={len(self.walls)}, grounds={len(self.grounds)})"

    @classmethod
    def from_panoramas(
        cls,
        images: Sequence[np.ndarray],
        *,
        patch: int = 64,
        per_image: int = 2,
        seed: int = 0,
    ) -> TextureBank:
        """Cut ``per_image`` wall and ``per_image`` ground patches (``patch``² texels, a power of two) at seeded
        random longitudes from every upright H×2H×3 uint8 panorama of ``images``."""
        if patch < 2 or patch & (patch - 1):
            raise ValueError(f"TextureBank: patch must be a power of two >= 2, got {patch}")
        if per_image < 1:
            raise ValueError(f"TextureBank: per_image must be >= 1, got {per_image}")
        rng = np.random.default_rng(seed)
        dirs = {
            kind: torch.cat([_patch_directions(kind, yaw, patch) for yaw in rng.uniform(-math.pi, math.pi, n)])
            for kind, n in (("wall", per_image), ("ground", per_image))
        }
        walls, grounds = [], []
        for k, image in enumerate(images):
            if image.ndim != 3 or image.shape[2] != 3 or image.shape[1] != 2 * image.shape[0]:
                raise ValueError(f"TextureBank: image {k} must be H×2H×3, got shape {image.shape}")
            erp = torch.from_numpy(_linear(image)).permute(2, 0, 1).unsqueeze(0).expand(per_image, -1, -1, -1)
            for kind, out, metres in (("wall", walls, WALL_METRES), ("ground", grounds, GROUND_METRES)):
                patches = sample_directions(erp, dirs[kind]).permute(0, 2, 3, 1).numpy()
                out.extend(Texture(_pyramid(p), metres) for p in patches)
        return cls(walls, grounds)


def textured_colour(
    texture: Texture,
    base: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    fp: np.ndarray,
    eye_height: float | None = None,
) -> np.ndarray:
    """Albedo N×3 from ``texture`` at surface coordinates (u, v) (metres) with footprints ``fp``, scaled so that
    its mean brightness is that of the procedural ``base`` colour (3,) it replaces: real hues and detail at the
    scene's exposure. On a wall (``v`` the height above the floor) ``eye_height`` puts the patch's centre row —
    the horizon of the photo it was cut from — at the camera's eye level, as in that photo."""
    if eye_height is not None:
        v = v - np.float32(eye_height - 0.5 * texture.metres)
    sample = texture.sample(u, v, fp)
    scale = float(np.mean(base)) / max(float(np.mean(texture.mean)), 1e-3)
    return sample * np.float32(min(scale, 4.0))
