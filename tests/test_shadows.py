"""The lighting lever: cast shadows (upright.synthetic._shadow) against ray marching and hand-placed scenes,
sunlight through a window, and what ``render(lighting=…)`` changes and leaves alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from upright.data import SyntheticPanoramas
from upright.synthetic import _indoor, render
from upright.synthetic._shadow import Occluders, point_visibility, sun_visibility
from upright.synthetic._trace import Box, Surface


def _sun(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    e, a = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)], np.float32)


def _points(*xyz: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arr = np.array(xyz, np.float32)
    return arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy()


def _marched_chord(inside, p: np.ndarray, d: np.ndarray, t_max: float, steps: int = 20000) -> float:
    t = (np.arange(steps) + 0.5) * (t_max / steps)
    q = p[None] + t[:, None] * d[None]
    return float(inside(q).sum() * t_max / steps)


OCCLUDERS = {
    "box": (
        Occluders(boxes=[Box(1.0, -0.5, 1.5, 0.7, 0.3, 4.0, angle=0.6)]),
        lambda q: (
            (np.abs(0.825 * (q[:, 0] - 1) + 0.565 * (q[:, 1] + 0.5)) < 1.5)
            & (np.abs(-0.565 * (q[:, 0] - 1) + 0.825 * (q[:, 1] + 0.5)) < 0.7)
            & (q[:, 2] > 0.3)
            & (q[:, 2] < 4.0)
        ),
    ),
    "cylinder": (
        Occluders(cylinders=[(0.5, 1.0, 0.8, 0.0, 3.0)]),
        lambda q: (np.hypot(q[:, 0] - 0.5, q[:, 1] - 1.0) < 0.8) & (q[:, 2] < 3.0) & (q[:, 2] > 0.0),
    ),
    "sphere": (
        Occluders(spheres=[(0.0, 0.5, 2.5, 1.2)]),
        lambda q: np.linalg.norm(q - np.array([0.0, 0.5, 2.5]), axis=1) < 1.2,
    ),
}


@pytest.mark.parametrize("kind", list(OCCLUDERS))
def test_sun_shadow_chord_matches_ray_marching(kind: str) -> None:
    """With a wide fixed penumbra, 1 − visibility is the chord / (2·width): compare it with a marched chord,
    over points around the object, some in its shadow and some not (so the culling is checked too)."""
    occluders, inside = OCCLUDERS[kind]
    rng = np.random.default_rng(0)
    sun = _sun(40.0, 200.0)
    pts = rng.uniform([-5, -5, 0], [5, 5, 0.2], (600, 3)).astype(np.float32)
    pts = pts[~inside(pts.astype(np.float64))]
    width = 50.0
    vis = sun_visibility(tuple(pts.T.copy()), sun, occluders, np.full(len(pts), width, np.float32), spread=0.0)
    chords = np.array([_marched_chord(inside, p.astype(np.float64), sun.astype(np.float64), 12.0) for p in pts])
    assert (chords > 0.2).sum() >= 15 and (chords == 0).sum() >= 100
    np.testing.assert_allclose(2 * width * (1 - vis), chords, atol=0.02)


def test_point_light_chord_matches_ray_marching() -> None:
    occluders, inside = OCCLUDERS["box"]
    light = (0.5, -0.2, 5.0)
    rng = np.random.default_rng(1)
    pts = rng.uniform([-5, -5, 0], [5, 5, 0.2], (200, 3)).astype(np.float32)
    width = 50.0
    vis = point_visibility(tuple(pts.T.copy()), light, occluders, np.full(len(pts), width, np.float32), size=0.0)
    chords = []
    for p in pts.astype(np.float64):
        to_light = np.array(light) - p
        dist = np.linalg.norm(to_light)
        chords.append(_marched_chord(inside, p, to_light / dist, dist))
    assert (np.array(chords) > 0.5).sum() >= 20
    np.testing.assert_allclose(2 * width * (1 - vis), chords, atol=0.02)


def test_a_pole_shadow_on_the_ground() -> None:
    """A 4 m pole under a sun 30° high in −x: its shadow runs 4·cot 30° = 6.93 m along +x from its foot."""
    pole = Occluders(cylinders=[(0.0, 0.0, 0.1, 0.0, 4.0)])
    sun = _sun(30.0, 180.0)
    length = 4 / math.tan(math.radians(30))
    pts = _points(
        (0.3, 0, 0), (0.5 * length, 0, 0), (0.9 * length, 0, 0), (1.1 * length, 0, 0), (3, 0.5, 0), (-2, 0, 0)
    )
    vis = sun_visibility(pts, sun, pole, np.full(6, 0.01, np.float32), spread=0.0)
    np.testing.assert_array_equal(vis, [0, 0, 0, 1, 1, 1])
    # The penumbra widens with the distance to the pole: the same point is fainter under a larger sun.
    soft = sun_visibility(pts, sun, pole, np.full(6, 0.01, np.float32), spread=0.02)
    assert soft[0] < 0.05 and 0.2 < soft[2] < 1


def test_surfaces_do_not_shadow_themselves() -> None:
    """Points on the sunlit faces of a box, a cylinder and a sphere see the sun; points behind them do not."""
    sun = _sun(35.0, 30.0)
    box = Occluders(boxes=[Box(0.0, 0.0, 1.0, 1.0, 0.0, 2.0)])
    on_top, on_face = (0.2, -0.3, 2.0), (1.0, 0.4, 1.0)  # the top and the +x face both face this sun
    behind = (-1.5, -0.9, 0.0)
    vis = sun_visibility(_points(on_top, on_face, behind), sun, box, np.full(3, 0.01, np.float32))
    np.testing.assert_allclose(vis, [1, 1, 0])
    n = sun.astype(np.float64)
    sphere = Occluders(spheres=[(0.0, 0.0, 3.0, 1.0)])
    lit_side, dark_side = (tuple(np.array([0.0, 0.0, 3.0]) + k * n) for k in (0.999, -1.001))
    vis = sun_visibility(_points(lit_side, dark_side), sun, sphere, np.full(2, 0.01, np.float32))
    np.testing.assert_allclose(vis, [1, 0])
    with pytest.raises(ValueError, match="above the horizon"):
        sun_visibility(_points((0, 0, 0)), _sun(-5.0, 0.0), box, np.ones(1, np.float32))


def test_a_lamp_shadow_under_a_table() -> None:
    table = Occluders(boxes=[Box(0.0, 0.0, 0.5, 0.5, 0.7, 0.75)])
    pts = _points((0, 0, 0), (0.3, 0.2, 0), (2.0, 0, 0), (0.1, 0.1, 0.75), (0, 0, 1.5))
    vis = point_visibility(pts, (0.0, 0.0, 2.5), table, np.full(5, 0.01, np.float32), size=0.0)
    np.testing.assert_array_equal(vis, [0, 0, 1, 1, 1])
    # A larger lamp softens the shadow's edge: just inside it, light leaks in.
    edge = _points((0.58, 0, 0))
    hard = point_visibility(edge, (0.0, 0.0, 2.5), table, np.full(1, 0.01, np.float32), size=0.0)
    soft = point_visibility(edge, (0.0, 0.0, 2.5), table, np.full(1, 0.01, np.float32), size=0.3)
    assert hard[0] == 0 and soft[0] > 0.3


def _floor(points: list[tuple[float, float]]) -> Surface:
    xy = np.array(points, np.float32)
    n = len(xy)
    zeros, ones = np.zeros(n, np.float32), np.ones(n, np.float32)
    return Surface(
        idx=np.arange(n),
        t=ones,
        dx=zeros,
        dy=zeros,
        dz=-ones,
        px=xy[:, 0].copy(),
        py=xy[:, 1].copy(),
        pz=zeros,
        nx=zeros,
        ny=zeros,
        nz=ones,
        u=xy[:, 0].copy(),
        v=xy[:, 1].copy(),
        obj=np.zeros(n, np.int16),
        footprint=np.full(n, 0.005, np.float32),
    )


def test_sunlight_through_a_window_onto_the_floor() -> None:
    """A window on the wall y = 0 (x in [1, 2], height in [1, 2]) under a sun 45° high in −y: the floor patch
    is the window moved by its height along +y, y in [1, 2], crossed by the mullions (x = 1.5, y = 1.62)."""
    room = _indoor.Room(size=(4.0, 4.0, 3.0), camera=(3.0, 3.0, 1.5), yaw=0.0)
    room.openings = [_indoor.Opening("window", 2, 1.0, 2.0, 1.0, 2.0, np.ones(3, np.float32))]
    room.sun = _sun(45.0, -90.0)
    floor = _floor([(1.25, 1.3), (1.25, 0.5), (1.25, 2.5), (2.5, 1.3), (1.5, 1.3), (1.25, 1.62), (1.75, 1.8)])
    lit = _indoor._sunlight(floor, room, None)
    cos45 = math.sqrt(0.5)
    np.testing.assert_allclose(lit, [cos45, 0, 0, 0, 0, 0, cos45], atol=1e-5)
    # A crate in the beam shadows the patch behind it.
    crate = Occluders(boxes=[Box(1.25, 0.6, 0.2, 0.2, 0.0, 0.9)])
    assert _indoor._sunlight(floor, room, crate)[0] == 0


def test_the_sun_shines_in_through_a_window() -> None:
    """add_lighting points the sun out through a window's wall, never from below, and not in rooms without one."""
    outward = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]], np.float32)
    with_sun = 0
    for index in range(40):
        room = _indoor.layout(np.random.default_rng([7, index, 1]))
        _indoor.add_lighting(np.random.default_rng([7, index, 31]), room)
        assert room.shadows
        walls = {op.wall for op in room.openings if op.kind == "window"}
        if room.sun is None:
            continue
        with_sun += 1
        assert room.sun[2] > 0 and walls
        assert max(float(outward[w] @ room.sun[:2]) for w in walls) > 0.2
    assert with_sun >= 10


def test_lighting_darkens_outdoor_scenes_and_leaves_the_sky() -> None:
    changed = 0
    for index in range(6):
        plain = render(index, seed=2, height=64, kind="outdoor")
        lit = render(index, seed=2, height=64, kind="outdoor", lighting=1.0)
        np.testing.assert_array_equal(lit, render(index, seed=2, height=64, kind="outdoor", lighting=1.0))
        np.testing.assert_array_equal(plain, render(index, seed=2, height=64, kind="outdoor", lighting=0.0))
        # Shadows only take the sun away; the sky casts none and is left alone.
        assert (lit <= plain).all()
        np.testing.assert_array_equal(lit[:6], plain[:6])
        changed += not np.array_equal(lit, plain)
    assert changed >= 3
    # Sparse scenes have nothing to cast a shadow.
    np.testing.assert_array_equal(
        render(1, height=32, kind="sparse", lighting=1.0), render(1, height=32, kind="sparse")
    )


def test_lighting_indoors_leaves_the_ceiling() -> None:
    changed = 0
    for index in range(4):
        plain = render(index, seed=3, height=64, kind="indoor")
        lit = render(index, seed=3, height=64, kind="indoor", lighting=1.0)
        # The furniture stands below the lamps and the sun comes in from above: the ceiling is unchanged.
        np.testing.assert_array_equal(lit[:4], plain[:4])
        changed += not np.array_equal(lit, plain)
    assert changed >= 3


def test_lighting_argument_errors_and_dataset() -> None:
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="lighting"):
            render(0, height=32, lighting=bad)
        with pytest.raises(ValueError, match="lighting"):
            SyntheticPanoramas(length=2, lighting=bad)
    data = SyntheticPanoramas(length=2, height=32, cache=False, lighting=0.5)
    assert data.source(1) == "synthetic:0:1:lighting0.5"
    np.testing.assert_array_equal(data[1]["upright"].permute(1, 2, 0).numpy(), render(1, height=32, lighting=0.5))


def test_benchmark_synthetic_times_the_levers(tmp_path, capsys) -> None:
    import argparse
    import json

    from upright.benchmarks import synthetic as bench

    out = tmp_path / "synthetic.json"
    args = argparse.Namespace(count=1, height=16, json=str(out), clutter=1.0, lighting=1.0)
    result = bench.run(args)
    assert result["lighting"] == 1.0 and result["clutter"] == 1.0
    assert set(result["kinds"]) == {"indoor", "outdoor", "sparse", "mixed"}
    assert json.loads(out.read_text())["lighting"] == 1.0
    assert "lighting 1" in capsys.readouterr().out
