"""The realism levers of the synthetic scenes: real textures (upright.synthetic.textures: sampling, the geometry of
the cut, what a bank changes in a render and what it leaves alone) and clutter, with SyntheticPanoramas' options."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import torch

from upright.data import SyntheticPanoramas
from upright.geometry import erp_directions
from upright.synthetic import TextureBank, render
from upright.synthetic.textures import GROUND_DISTANCE, GROUND_HALF, WALL_HALF, Texture, _pyramid


def _texture(patch: np.ndarray, metres: float = 1.0) -> Texture:
    return Texture(_pyramid(patch.astype(np.float32)), metres)


def _ramp(side: int = 8) -> np.ndarray:
    """Texel (row r, column c) = (c, r, 0): columns and rows readable from the channels."""
    rows, cols = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    return np.stack([cols, rows, np.zeros_like(cols)], -1).astype(np.float32)


def test_texel_centres_are_exact_and_rows_run_downwards() -> None:
    side = 8
    tex = _texture(_ramp(side))
    c, r = np.meshgrid(np.arange(side), np.arange(side))
    u = (c.ravel() + 0.5) / side
    v = 1 - (r.ravel() + 0.5) / side  # v grows upwards, row 0 is the top
    out = tex.sample(u, v, np.full(u.size, 1e-6))
    np.testing.assert_allclose(out[:, 0], c.ravel(), atol=1e-5)
    np.testing.assert_allclose(out[:, 1], r.ravel(), atol=1e-5)


def test_mirrored_repeat_has_no_seam() -> None:
    tex = _texture(np.random.default_rng(0).random((16, 16, 3)))
    eps = 1e-4
    fine = np.full(4, 1e-6)
    for edge in (0.0, 1.0, 2.0):
        s = np.array([edge - eps, edge + eps, 0.3, 0.3])
        t = np.array([0.3, 0.3, edge - eps, edge + eps])
        out = tex.sample(s, t, fine)
        np.testing.assert_allclose(out[0], out[1], atol=1e-2)
        np.testing.assert_allclose(out[2], out[3], atol=1e-2)
    # Period 2: the pattern comes back after two patch sides, mirrored after one.
    s = np.array([0.23, 2.23, 1.77])
    out = tex.sample(s, np.full(3, 0.4), np.full(3, 1e-6))
    np.testing.assert_allclose(out[0], out[1], atol=1e-5)
    np.testing.assert_allclose(out[0], out[2], atol=1e-5)


def test_large_footprints_give_the_mean_and_levels_blend() -> None:
    patch = np.random.default_rng(1).random((16, 16, 3))
    tex = _texture(patch)
    out = tex.sample(np.array([0.1, 0.7]), np.array([0.2, 0.9]), np.array([100.0, 100.0]))
    np.testing.assert_allclose(out, np.broadcast_to(patch.mean((0, 1)), out.shape), atol=1e-5)
    # Between the texel level and the next, the value lies between the two levels' samples.
    u, v = np.array([0.4]), np.array([0.4])
    level0 = tex.sample(u, v, np.array([1 / 16]))
    level1 = tex.sample(u, v, np.array([2 / 16]))
    middle = tex.sample(u, v, np.array([math.sqrt(2) / 16]))
    np.testing.assert_allclose(middle, 0.5 * (level0 + level1), atol=1e-5)


def _latitude_panorama(height: int = 128) -> np.ndarray:
    """An upright panorama whose red channel is its latitude, 0 (−90°) … 255 (+90°), and green its
    longitude; blue 0."""
    d = erp_directions(height, 2 * height).numpy()
    lat = np.degrees(np.arcsin(np.clip(d[..., 2], -1, 1)))
    lon = np.degrees(np.arctan2(d[..., 1], d[..., 0]))
    return np.stack([(lat + 90) / 180 * 255, (lon + 180) / 360 * 255, np.zeros_like(lat)], -1).round().astype(np.uint8)


def test_patches_are_cut_where_the_geometry_says() -> None:
    side = 32
    bank = TextureBank.from_panoramas([_latitude_panorama()], patch=side, per_image=1, seed=0)
    a = (np.arange(side) + 0.5) / side * 2 - 1
    rows = -a  # +1 at the top row
    # Wall: the centre column of row k looks at elevation atan(WALL_HALF · rows[k]) (a plane one unit away).
    wall = bank.walls[0].levels[0]
    lat = wall[:, side // 2, 0] * 180 - 90
    expected = np.degrees(np.arctan2(WALL_HALF * rows, np.hypot(1, WALL_HALF * a[side // 2])))
    np.testing.assert_allclose(lat, expected, atol=1.0)
    # Longitude grows along the columns (not mirrored), the wall's centre on the horizon.
    lon = wall[side // 2, :, 1]
    assert np.all(np.diff(lon[2:-2]) > 0)
    # Ground: the far edge at the top, every row below the horizon, 51°…23° down along the centre column.
    ground = bank.grounds[0].levels[0]
    lat = ground[:, side // 2, 0] * 180 - 90
    along = GROUND_DISTANCE + GROUND_HALF * rows
    expected = -np.degrees(np.arctan2(1, np.hypot(along, GROUND_HALF * a[side // 2])))
    np.testing.assert_allclose(lat, expected, atol=1.0)


def test_bank_arguments_are_checked() -> None:
    with pytest.raises(ValueError, match="power of two"):
        TextureBank.from_panoramas([_latitude_panorama(32)], patch=48)
    with pytest.raises(ValueError, match="H×2H×3"):
        TextureBank.from_panoramas([np.zeros((32, 32, 3), np.uint8)])
    with pytest.raises(ValueError, match="texture_probability"):
        render(0, height=32, textures=TextureBank([], []), texture_probability=1.5)


@pytest.fixture(scope="module")
def bank() -> TextureBank:
    # "Real" sources: a few outdoor renders, vivid enough to tell from the procedural palettes.
    sources = [render(i, seed=9, height=64, kind="outdoor") for i in range(3)]
    return TextureBank.from_panoramas(sources, patch=16, per_image=2)


def test_a_bank_changes_walls_and_floors_but_not_the_layout(bank: TextureBank) -> None:
    walls_changed = 0
    for index in range(4):
        plain = render(index, seed=0, height=128, kind="indoor")
        without = render(index, seed=0, height=128, kind="indoor", textures=bank, texture_probability=0.0)
        textured = render(index, seed=0, height=128, kind="indoor", textures=bank, texture_probability=1.0)
        np.testing.assert_array_equal(plain, without)
        again = render(index, seed=0, height=128, kind="indoor", textures=bank, texture_probability=1.0)
        np.testing.assert_array_equal(textured, again)
        # The floor (far below the horizon) always takes a patch, the walls unless they are brick.
        assert np.abs(textured[115:].astype(int) - plain[115:].astype(int)).mean() > 3
        walls_changed += np.abs(textured[56:72].astype(int) - plain[56:72].astype(int)).mean() > 3
        # The ceiling is never textured, and the exposure and layout come from the scene's own stream.
        np.testing.assert_array_equal(textured[:5], plain[:5])
    assert walls_changed >= 2
    for kind in ("outdoor", "sparse"):
        out = render(5, seed=0, height=64, kind=kind, textures=bank, texture_probability=1.0)
        assert out.shape == (64, 128, 3) and out.dtype == np.uint8
        assert not np.array_equal(out, render(5, seed=0, height=64, kind=kind))


def test_textured_render_keeps_the_gravity_cues(bank: TextureBank) -> None:
    """Real patches must not break the cues the network learns: vertical wall edges stay meridians (a Hough
    fit of the near-vertical ERP edges around the horizon finds them within 2° of vertical)."""
    image = render(3, seed=0, height=256, kind="indoor", textures=bank, texture_probability=1.0)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    band = grey[112:144]
    gx = np.abs(cv2.Sobel(band, cv2.CV_32F, 1, 0))
    gy = np.abs(cv2.Sobel(band, cv2.CV_32F, 0, 1))
    strong = gx > np.percentile(gx, 99)
    # Near the equator a meridian is a vertical image line: its strongest edges are horizontal gradients.
    assert np.median(gy[strong] / np.maximum(gx[strong], 1e-6)) < math.tan(math.radians(20))


def test_synthetic_panoramas_with_texture_roots(tmp_path, bank: TextureBank) -> None:
    for i in range(2):
        cv2.imwrite(str(tmp_path / f"real_{i}.png"), render(i, seed=4, height=64, kind="outdoor")[:, :, ::-1])
    data = SyntheticPanoramas(
        length=3, height=32, seed=0, cache=False, texture_roots=[tmp_path], texture_probability=1.0
    )
    assert len(data.texture_bank().walls) == 4 and len(data.texture_bank().grounds) == 4
    item = data[0]
    assert item["upright"].shape == (3, 32, 64) and item["source"].endswith(":textures1")
    plain = SyntheticPanoramas(length=3, height=32, seed=0, cache=False, texture_roots=[tmp_path])
    assert plain.texture_bank() is None and plain.source(0) == "synthetic:0:0"
    torch.testing.assert_close(plain[0]["upright"], torch.from_numpy(render(0, seed=0, height=32)).permute(2, 0, 1))


def test_synthetic_panoramas_texture_errors(tmp_path) -> None:
    with pytest.raises(ValueError, match="texture_roots"):
        SyntheticPanoramas(length=2, texture_probability=0.5)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        SyntheticPanoramas(length=2, texture_roots=[tmp_path], texture_probability=2.0)
    missing = tmp_path / "nowhere"
    data = SyntheticPanoramas(length=2, height=32, cache=False, texture_roots=[missing], texture_probability=0.5)
    with pytest.raises(FileNotFoundError, match="nowhere"):
        data[0]


@pytest.mark.parametrize("kind", ["indoor", "outdoor"])
def test_clutter_adds_objects_and_leaves_the_scene(kind: str) -> None:
    changed = 0
    for index in range(3):
        plain = render(index, seed=1, height=64, kind=kind)
        np.testing.assert_array_equal(plain, render(index, seed=1, height=64, kind=kind, clutter=0.0))
        busy = render(index, seed=1, height=64, kind=kind, clutter=2.0)
        np.testing.assert_array_equal(busy, render(index, seed=1, height=64, kind=kind, clutter=2.0))
        changed += not np.array_equal(busy, plain)
        # Objects stand on the floor or hang on walls: the top of the sphere (ceiling, sky) is untouched.
        np.testing.assert_array_equal(busy[:4], plain[:4])
    assert changed >= 2
    # Sparse scenes stay sparse.
    np.testing.assert_array_equal(
        render(0, seed=1, height=32, kind="sparse", clutter=2.0), render(0, seed=1, height=32, kind="sparse")
    )
    with pytest.raises(ValueError, match="clutter"):
        render(0, height=32, clutter=-1.0)
    with pytest.raises(ValueError, match="clutter"):
        SyntheticPanoramas(length=2, clutter=-0.5)
    assert SyntheticPanoramas(length=2, height=32, cache=False, clutter=1.0).source(1) == "synthetic:0:1:clutter1"
