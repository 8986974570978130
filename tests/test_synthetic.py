"""upright.synthetic: the procedural upright panoramas (shape, determinism, mix, resolution independence,
gravity cues, seam) and its argument checks. Each cue check is also run on a counterexample it must reject."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import torch

from upright.synthetic import KINDS, pick_kind, render


def _grey(image: np.ndarray) -> np.ndarray:
    return image.astype(np.float32).mean(-1)


def _vertical_edge_energy(image: np.ndarray) -> float:
    """Mean |horizontal gradient| in the band ±22.5° around the equator (vertical edges there)."""
    g = _grey(image)
    h = g.shape[0]
    return float(np.abs(np.diff(g[h // 2 - h // 8 : h // 2 + h // 8], axis=1)).mean())


def _horizon_step(image: np.ndarray) -> float:
    """Mean brightness just above latitude 0 minus just below it (bands of H/16 rows)."""
    g = _grey(image)
    h = g.shape[0]
    return float(g[h // 2 - h // 16 : h // 2].mean() - g[h // 2 : h // 2 + h // 16].mean())


def _seam_ratio(images: list[np.ndarray]) -> float:
    """Mean |column 0 − column W−1| over mean |adjacent column difference|: ~1 for a continuous seam."""
    seam = np.mean([np.abs(_grey(im)[:, 0] - _grey(im)[:, -1]).mean() for im in images])
    adjacent = np.mean([np.abs(np.diff(_grey(im), axis=1)).mean() for im in images])
    return float(seam / adjacent)


@pytest.mark.parametrize("height", [16, 64, 256])
@pytest.mark.parametrize("kind", [*KINDS, None])
def test_shape_and_dtype(height: int, kind: str | None) -> None:
    image = render(7, height=height, kind=kind)
    assert image.dtype == np.uint8
    assert image.shape == (height, 2 * height, 3)
    assert image.flags.c_contiguous
    assert image.std() > 3  # not a blank frame


def test_odd_height() -> None:
    assert render(0, height=17).shape == (17, 34, 3)


def test_deterministic_whatever_the_call_order_and_global_rng() -> None:
    first = render(5, seed=3, height=64)
    render(6, seed=3, height=64)
    render(5, seed=4, height=128)
    np.random.seed(123)
    torch.manual_seed(123)
    np.random.rand(10)
    again = render(5, seed=3, height=64)
    assert first.tobytes() == again.tobytes()


def test_index_and_seed_change_the_image() -> None:
    base = render(5, seed=3, height=64, kind="indoor")
    for other in (render(6, seed=3, height=64, kind="indoor"), render(5, seed=4, height=64, kind="indoor")):
        assert np.abs(base.astype(int) - other.astype(int)).mean() > 10


def test_default_kind_mix_and_agreement_with_explicit_kind() -> None:
    kinds = [pick_kind(i, seed=0) for i in range(50)]
    counts = {k: kinds.count(k) for k in KINDS}
    # 60 / 30 / 10 % expected; binomial bounds loose enough never to flake, tight enough to catch a bug.
    assert 20 <= counts["indoor"] <= 40, counts
    assert 6 <= counts["outdoor"] <= 26, counts
    assert 1 <= counts["sparse"] <= 12, counts
    assert [pick_kind(i, seed=1) for i in range(50)] != kinds
    for i in range(3):
        assert render(i, height=32).tobytes() == render(i, height=32, kind=kinds[i]).tobytes()


@pytest.mark.parametrize("kind", KINDS)
def test_resolution_independence(kind: str) -> None:
    for index in range(2):
        big = cv2.resize(render(index, kind=kind, height=256), (128, 64), interpolation=cv2.INTER_AREA)
        small = render(index, kind=kind, height=64)
        unrelated = render(index + 100, kind=kind, height=64)
        diff = np.abs(big.astype(np.float32) - small).mean()
        assert diff < 6, f"{kind} {index}: downscaled 256 vs 64 differ by {diff:.1f} grey levels"
        assert diff < 0.25 * np.abs(unrelated.astype(np.float32) - small).mean()


def test_indoor_has_vertical_edges() -> None:
    energies = [_vertical_edge_energy(render(i, kind="indoor", height=128)) for i in range(8)]
    assert min(energies) > 1.0, energies
    assert np.mean(energies) > 2.5, energies
    flat = np.full((128, 256, 3), 128, np.uint8)
    assert _vertical_edge_energy(flat) < 1.0


def test_outdoor_and_sparse_have_a_horizon_at_latitude_zero() -> None:
    for kind in ("outdoor", "sparse"):
        steps = [_horizon_step(render(i, kind=kind, height=128)) for i in range(8)]
        assert np.mean(steps) > 15, (kind, steps)
        assert sum(s > 5 for s in steps) >= 6, (kind, steps)
    # The same test on a horizon moved off latitude 0 (a 10° pitch as a vertical shift) must fail.
    shifted = [np.roll(render(i, kind="sparse", height=128), 128 // 18, axis=0) for i in range(4)]
    assert np.mean([abs(_horizon_step(im)) for im in shifted]) < 0.5 * np.mean(
        [_horizon_step(render(i, kind="sparse", height=128)) for i in range(4)]
    )


def test_top_brighter_than_bottom() -> None:
    images = [_grey(render(i, height=64)) for i in range(20)]
    top = np.mean([g[:32].mean() for g in images])
    bottom = np.mean([g[32:].mean() for g in images])
    assert top > bottom + 20, (top, bottom)
    assert sum(g[:32].mean() > g[32:].mean() for g in images) >= 16


def test_seam_is_continuous() -> None:
    images = [render(i, height=128) for i in range(10)]
    assert _seam_ratio(images) < 2.0
    # Counterexample: the same images cut open at the centre column instead.
    cut = [np.concatenate([im[:, 128:], im[:, :128][:, ::-1]], axis=1) for im in images]
    assert _seam_ratio(cut) > 2.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"height": 15}, "height"),
        ({"height": 0}, "height"),
        ({"height": 64.0}, "height"),
        ({"height": True}, "height"),
        ({"kind": "space"}, "kind"),
        ({"kind": "Indoor"}, "kind"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
    ],
)
def test_bad_arguments(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        render(0, **kwargs)


@pytest.mark.parametrize("index", [-1, 2.0, "3", None])
def test_bad_index(index: object) -> None:
    with pytest.raises(ValueError, match="index"):
        render(index)  # type: ignore[arg-type]


def test_numpy_integers_are_accepted() -> None:
    assert render(np.int64(2), seed=np.int32(1), height=np.int64(16)).shape == (16, 32, 3)
