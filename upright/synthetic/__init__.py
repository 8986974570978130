"""Procedural UPRIGHT equirectangular panoramas: the embedded default dataset (nothing is downloaded).

``render(index, seed=..., height=...)`` ray-casts a random scene, fully determined by (seed, index), into an
H×2H uint8 RGB ERP image in the pixel convention of docs/conventions.md §1 (directions from
``upright.geometry.erp_directions``; z up, so the horizon of an outdoor scene is the row band at latitude 0).
The camera is upright; tilting is done downstream.

Scenes carry the cues real photos carry for the gravity direction:

* ``"indoor"`` (~60 % of ``kind=None``): a Manhattan room with textured walls, floor and ceiling, doors,
  bright windows, ceiling lights and furniture boxes; vertical corners and jambs, horizontal junctions.
* ``"outdoor"`` (~30 %): sky with clouds and sun, a textured ground plane, buildings with window grids,
  poles, trees, sometimes a road.
* ``"sparse"`` (~10 %): open field, desert or sea: sky, a straight horizon and little else.

Textures are functions of world coordinates, band-limited by the pixel footprint, so the structure is
resolution independent: ``render(i, height=64)`` looks like a downscaled ``render(i, height=512)``. With a
:class:`~upright.synthetic.textures.TextureBank` (patches cut from real upright panoramas), walls, floors,
facades and the ground take real textures instead (``render(i, textures=bank)``), sampled the same way.
``render(i, lighting=p)`` makes a scene cast shadows with probability p (the sun's outdoors; the lamps' and
sunlight through a window indoors), with penumbrae band-limited the same way.
"""

from __future__ import annotations

import numbers

import numpy as np

from upright.synthetic._indoor import render_indoor
from upright.synthetic._outdoor import render_outdoor
from upright.synthetic.textures import Texture, TextureBank

__all__ = ["KINDS", "MIN_HEIGHT", "TextureBank", "pick_kind", "render"]

KINDS = ("indoor", "outdoor", "sparse")
MIN_HEIGHT = 16
# Cumulative probabilities of KINDS for kind=None: 60 % indoor, 40 % outdoor of which a quarter sparse.
_KIND_CDF = (0.6, 0.9)


def _check_int(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"render: {name} must be an integer, got {value!r}")
    if value < minimum:
        raise ValueError(f"render: {name} must be >= {minimum}, got {value}")
    return int(value)


def pick_kind(index: int, *, seed: int = 0) -> str:
    """The scene kind that ``render(index, seed=seed, kind=None)`` draws."""
    u = np.random.default_rng([_check_int("seed", seed, 0), _check_int("index", index, 0), 0]).random()
    return KINDS[int(np.searchsorted(_KIND_CDF, u, side="right"))]


def render(
    index: int,
    *,
    seed: int = 0,
    height: int = 256,
    kind: str | None = None,
    textures: TextureBank | None = None,
    texture_probability: float = 0.5,
    clutter: float = 0.0,
    lighting: float = 0.0,
) -> np.ndarray:
    """Render upright panorama `index` of the synthetic set `seed` as uint8 ``height×2·height×3`` RGB.

    Deterministic in (seed, index, kind, textures): the same call returns identical bytes, whatever the call
    order or global RNG state. ``kind=None`` draws the kind from (seed, index) (see :func:`pick_kind`), and then
    gives the same image as passing that kind explicitly. Any ``height >= 16``; the scene does not depend on it.
    With ``textures``, the walls (facades outdoors) and the floor (the ground) each take a patch of the bank with
    probability ``texture_probability``, drawn from a stream of their own: the scene's layout, lights and
    colours elsewhere are those of the same call without a bank. ``clutter`` > 0 adds, from one more stream of
    its own, about 3·clutter framed pictures and 3·clutter pieces of furniture to a room, or 3·clutter pieces of
    street furniture (cars, kiosks, benches, bins) and 3·clutter poles to a non-sparse outdoor scene. With
    probability ``lighting``, drawn from a stream of its own, the scene casts shadows: outdoors every object
    shadows the sun (unless the sky is overcast); indoors the furniture shadows the ceiling lights, and in most
    rooms with windows the sun shines in through one of them.

    Raises:
        ValueError: `index` or `seed` not a non-negative integer, `height` < 16, an unknown `kind`,
            `texture_probability` or `lighting` outside [0, 1], or a negative `clutter`.
    """
    index = _check_int("index", index, 0)
    seed = _check_int("seed", seed, 0)
    height = _check_int("height", height, MIN_HEIGHT)
    if kind is None:
        kind = pick_kind(index, seed=seed)
    elif kind not in KINDS:
        raise ValueError(f"render: kind must be one of {KINDS} or None, got {kind!r}")
    if not clutter >= 0:
        raise ValueError(f"render: clutter must be >= 0, got {clutter}")
    if not 0 <= lighting <= 1:
        raise ValueError(f"render: lighting must be in [0, 1], got {lighting}")
    # One independent stream per kind (so that kind=None and the explicit kind agree) and per lever (so that a
    # lever leaves the rest of the scene as it was).
    k = KINDS.index(kind)
    rng = np.random.default_rng([seed, index, 1 + k])
    picked = _pick_textures(textures, texture_probability, np.random.default_rng([seed, index, 11 + k]))
    clutter_rng = np.random.default_rng([seed, index, 21 + k])
    lighting_rng = np.random.default_rng([seed, index, 31 + k])
    lit = bool(lighting_rng.random() < lighting)
    if kind == "indoor":
        image = render_indoor(rng, height, picked, clutter, clutter_rng, lighting_rng if lit else None)
    else:
        image = render_outdoor(rng, height, kind == "sparse", picked, clutter, clutter_rng, lit)
    return _to_uint8(image, rng)


def _pick_textures(bank: TextureBank | None, probability: float, rng: np.random.Generator) -> dict[str, Texture]:
    """The bank's patches for a scene's walls and ground, each with `probability` (none without a bank)."""
    if not 0 <= probability <= 1:
        raise ValueError(f"render: texture_probability must be in [0, 1], got {probability}")
    picked: dict[str, Texture] = {}
    if bank is None:
        return picked
    for name, pool in (("wall", bank.walls), ("ground", bank.grounds)):
        draw, which = rng.random(), rng.integers(1 << 31)
        if pool and draw < probability:
            picked[name] = pool[which % len(pool)]
    return picked


def _tone_curve(x: np.ndarray) -> np.ndarray:
    """Linear up to 0.8, then a smooth roll-off to 1: bright windows and the sun saturate without banding."""
    knee = 0.8
    return np.where(x > knee, knee + (1 - knee) * (1 - np.exp(-(x - knee) / (1 - knee))), x)


_TONE_STEPS = 1024  # LUT entries per unit of scene radiance
_TONE_LUT = (np.clip(_tone_curve((np.arange(4 * _TONE_STEPS) + 0.5) / _TONE_STEPS), 0, 1) * 255 + 0.5).astype(np.uint8)


def _to_uint8(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Camera response: exposure and white-balance jitter, the tone curve, 8-bit quantisation (one LUT)."""
    gain = rng.uniform(0.85, 1.15) * rng.uniform(0.95, 1.05, 3)
    x = image * (gain * _TONE_STEPS).astype(np.float32)
    np.clip(x, 0, _TONE_LUT.size - 1, out=x)
    return _TONE_LUT.take(x.astype(np.int32))
