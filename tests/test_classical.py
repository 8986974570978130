"""The training-free line-based baseline (upright.classical): recovery, declining, hybrid refinement."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
import torch

from upright.classical import VPConfig, estimate_up, extract_segments
from upright.classical.lines import erp_gray, lift_face_points
from upright.geometry import cube_face_directions, tilt, up_vector
from upright.methods import refine_with_prior
from upright.metrics.functional import up_vector_error
from upright.synthetic import render


@functools.lru_cache(maxsize=8)
def _scene(index: int, kind: str, height: int = 256) -> torch.Tensor:
    image = render(index, height=height, kind=kind)
    return torch.from_numpy(image).permute(2, 0, 1)[None].float() / 255.0  # 1×3×H×W


def _tilted(index: int, kind: str, pitch: float, roll: float) -> torch.Tensor:
    return tilt(_scene(index, kind), pitch, roll)[0]  # 3×H×W


def _error(pitch: float, roll: float, gt: tuple[float, float]) -> float:
    return up_vector_error(torch.tensor([[pitch, roll]]), torch.tensor([gt])).item()


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1.0, 1.0))))


def test_lifted_face_points_match_cube_face_directions() -> None:
    face = 16
    dirs = cube_face_directions(face, dtype=torch.float64).numpy()
    k, row, col = np.array([0, 2, 4, 5]), np.array([0, 3, 15, 7]), np.array([5, 0, 9, 15])
    rays = lift_face_points(k, col.astype(float), row.astype(float), face)
    expected = dirs[k, row, col] / np.linalg.norm(dirs[k, row, col], axis=-1, keepdims=True)
    np.testing.assert_allclose(rays, expected, atol=1e-12)


def test_segment_normals_are_orthogonal_to_their_endpoints() -> None:
    segs = extract_segments(erp_gray(_tilted(4, "indoor", 10.0, -5.0), 512))
    assert len(segs) > 50
    np.testing.assert_allclose(np.abs((segs.normals * segs.a).sum(-1)), 0, atol=1e-9)
    np.testing.assert_allclose(np.abs((segs.normals * segs.b).sum(-1)), 0, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(segs.normals, axis=-1), 1, atol=1e-9)


# Room 4 has clear verticals and a bright ceiling: every tilt, 60° included, must come back within 1°.
@pytest.mark.parametrize(
    "pitch, roll", [(0.0, 0.0), (15.0, -10.0), (-30.0, 25.0), (45.0, 0.0), (0.0, -60.0), (60.0, 10.0)]
)
def test_recovers_tilted_manhattan_room(pitch: float, roll: float) -> None:
    result = estimate_up(_tilted(4, "indoor", pitch, roll))
    assert result is not None, "a well-lit Manhattan room must be answered"
    assert _error(result.pitch, result.roll, (pitch, roll)) < 1.0
    assert 0.0 < result.confidence <= 1.0 and result.inliers >= VPConfig().min_inliers
    np.testing.assert_allclose(result.up, up_vector(result.pitch, result.roll).double().numpy(), atol=1e-6)


# Under a 45° total tilt the vertical is the Manhattan axis nearest the zenith: any room must be recovered.
@pytest.mark.parametrize("index, pitch, roll", [(0, 20.0, -10.0), (1, -25.0, 15.0), (2, 10.0, 28.0), (3, -28.0, -20.0)])
def test_recovers_rooms_under_45_degrees(index: int, pitch: float, roll: float) -> None:
    result = estimate_up(_tilted(index, "indoor", pitch, roll))
    assert result is not None
    assert _error(result.pitch, result.roll, (pitch, roll)) < 1.0


@pytest.mark.parametrize("index, pitch, roll", [(0, 12.0, -20.0), (1, -25.0, 5.0), (2, 30.0, 30.0), (3, -5.0, 40.0)])
def test_sparse_scene_is_declined(index: int, pitch: float, roll: float) -> None:
    # A feature-sparse field has too few straight lines: the method must say so rather than guess (these
    # scenes were measured to be declined; a change that answers them must show it answers them right).
    result = estimate_up(_tilted(index, "sparse", pitch, roll))
    assert result is None, f"answered a sparse scene: {result}"


@pytest.mark.parametrize("value", [0.0, 0.5, 1.0])
def test_declines_flat_image(value: float) -> None:
    assert estimate_up(np.full((256, 512, 3), value, np.float32)) is None


def test_declines_noise() -> None:
    noise = np.random.default_rng(0).integers(0, 256, (256, 512, 3), dtype=np.uint8)
    assert estimate_up(noise) is None


def test_accepts_any_height_and_layout() -> None:
    image = _tilted(4, "indoor", 20.0, -15.0)  # 3×256×512 float
    as_numpy = (image.permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    for erp in (image[None], as_numpy):
        result = estimate_up(erp)
        assert result is not None and _error(result.pitch, result.roll, (20.0, -15.0)) < 1.0
    with pytest.raises(ValueError, match="2:1"):
        estimate_up(np.zeros((100, 150, 3), np.uint8))


def test_hybrid_improves_a_noisy_prior_with_evidence_and_keeps_it_without() -> None:
    rng = np.random.default_rng(0)
    for index, kind in [(0, "indoor"), (1, "indoor"), (2, "outdoor"), (3, "outdoor"), (0, "sparse"), (5, "indoor")]:
        gt = tuple(float(a) for a in rng.uniform(-40.0, 40.0, 2))
        prior = (gt[0] + rng.normal(0.0, 3.0), gt[1] + rng.normal(0.0, 3.0))
        hybrid = refine_with_prior(_tilted(index, kind, *gt), *prior)
        prior_error, error = _error(*prior, gt), _error(hybrid.pitch, hybrid.roll, gt)
        if kind == "sparse":  # no lines: the prior is kept, unchanged
            assert hybrid.fallback and error == pytest.approx(prior_error, abs=1e-6)
        else:  # lines or a horizon: used, and far better than the prior (1.5–4.3° off here)
            assert not hybrid.fallback and error < min(1.0, 0.5 * prior_error), (kind, index, error, prior_error)


def test_weak_evidence_refines_the_prior_only_within_two_sigma() -> None:
    from upright.classical.lines import Segments
    from upright.classical.vp import Candidate, choose_with_prior

    none = Segments(*(np.zeros((0, 3)),) * 3, np.zeros(0), np.zeros(0, int))
    prior = np.array([0.0, 0.0, 1.0])

    def answer(angle_deg: float, strength: float, **config: float) -> float | None:
        v = np.array([math.sin(math.radians(angle_deg)), 0.0, math.cos(math.radians(angle_deg))])
        sky = Candidate(v, "skyline", support=3.0, count=20, quality=strength)
        result = choose_with_prior(none, prior, 3.0, 45.0, VPConfig(**config), [sky])
        return None if result.fallback else math.degrees(math.acos(min(1.0, float(result.up @ prior))))

    assert answer(5.0, 0.4) == pytest.approx(5.0, abs=1e-6)  # weak, inside 2σ = 6°: refines the prior
    assert answer(8.0, 0.4) is None  # weak, outside 2σ (inside the 10° radius): the prior is kept
    assert answer(8.0, 0.4, prior_weak_sigmas=math.inf) == pytest.approx(8.0, abs=1e-6)
    assert answer(8.0, 0.8) == pytest.approx(8.0, abs=1e-6)  # strong evidence may overrule the prior
