"""upright.methods: the network method's rotation ensembling and refinement, the hybrid, calibration."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
import torch
from torch import nn

from upright.benchmarks.real import row_switches
from upright.classical import VPConfig, estimate_up
from upright.geometry import erp_directions, tilt, up_vector, up_vector_to_angles
from upright.methods import (
    Calibration,
    Estimate,
    HybridMethod,
    LineMethod,
    Method,
    NetworkMethod,
    build_method,
    method_config,
    refine_with_prior,
)
from upright.methods.calibration import Curve, fit_curve, isotonic
from upright.methods.network import _apply_copy, copy_rotations, robust_mean
from upright.synthetic import render


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1.0, 1.0))))


def _offset(up: np.ndarray, degrees: float, seed: int) -> np.ndarray:
    """``up`` rotated by ``degrees`` towards a random perpendicular direction."""
    a = np.random.default_rng(seed).normal(size=3)
    a -= (a @ up) * up
    a /= np.linalg.norm(a)
    t = math.radians(degrees)
    return math.cos(t) * up + math.sin(t) * a


def _zenith_dot(height: int = 64) -> torch.Tensor:
    """1×3×H×2H upright image: a bright Gaussian spot at the zenith, dark elsewhere."""
    d = erp_directions(height, 2 * height, dtype=torch.float64)
    spot = torch.exp(-(1.0 - d[..., 2]) / 0.01)  # ~8° wide
    return spot.float().expand(1, 3, height, 2 * height).contiguous()


class SpotNet(nn.Module):
    """Reads the tilt off a zenith spot: the brightness-weighted mean direction is R·ẑ (sub-pixel exact)."""

    def __init__(self, img_height: int = 64) -> None:
        super().__init__()
        self.img_height = img_height
        self.calls = 0

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        self.calls += 1
        h, w = erp.shape[-2:]
        d = erp_directions(h, w, dtype=torch.float64)
        weight = erp[:, 0].double() ** 4 * torch.cos(torch.asin(d[..., 2]))  # B×H×W, solid-angle weighted
        up = torch.einsum("bhw,hwc->bc", weight, d)
        return {"angles": up_vector_to_angles(up / up.norm(dim=-1, keepdim=True)).float()}


@pytest.mark.parametrize("count", [2, 4, 8])
def test_copies_show_the_up_vector_at_q_times_u(count: int) -> None:
    upright = _zenith_dot()
    pitch, roll = 25.0, -40.0
    tilted = tilt(upright, pitch, roll)
    u = up_vector(pitch, roll).double().numpy()
    net = SpotNet()
    for shift, mirrored, q in copy_rotations(count, tilted.shape[-1]):
        seen = up_vector(*net(_apply_copy(tilted, shift, mirrored), None)["angles"][0].double()).numpy()
        assert _angle(seen, q @ u) < 0.5, (shift, mirrored)
        assert np.allclose(q.T @ q, np.eye(3))


def test_copies_are_distinct_column_permutations() -> None:
    copies = copy_rotations(8, 128)
    assert len({(s, m) for s, m, _ in copies}) == 8
    assert [s for s, _, _ in copies] == [0, 0, 32, 32, 64, 64, 96, 96]
    with pytest.raises(ValueError, match="at least 1"):
        copy_rotations(0, 128)


@pytest.mark.parametrize("ensemble,refine", [(1, 0), (8, 0), (4, 2)])
def test_network_method_recovers_the_tilt_with_every_switch(ensemble: int, refine: int) -> None:
    upright = _zenith_dot(64)
    gts = [(10.0, 5.0), (-35.0, 50.0), (70.0, -20.0)]
    images = [(tilt(upright, p, r)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8) for p, r in gts]
    method = NetworkMethod(network=SpotNet(64), ensemble=ensemble, refine_steps=refine)
    method.network.calls = 0  # (the constructor probed its outputs once)
    estimates = method.estimate(images)
    for (p, r), estimate in zip(gts, estimates, strict=True):
        assert estimate.answered and estimate.source == "network"
        assert _angle(estimate.up, up_vector(p, r).double().numpy()) < 1.0
        assert 0.0 <= estimate.confidence <= 1.0 and estimate.sigma_deg > 0
    assert method.network.calls == (1 + refine)  # one forward per step: every copy in one batch
    if ensemble > 1:
        assert all(e.extra["spread_deg"] < 1.0 for e in estimates)


class BatchCountingSpotNet(SpotNet):
    """SpotNet that records the batch of every call: how many rotated copies each step ran."""

    def __init__(self, img_height: int = 64) -> None:
        super().__init__(img_height)
        self.batches: list[int] = []

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        self.batches.append(erp.shape[0])
        return super().forward(erp, cube)


def test_the_refinement_steps_before_the_last_can_run_fewer_copies() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, -30.0, 25.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    truth = up_vector(-30.0, 25.0).double().numpy()
    method = NetworkMethod(network=BatchCountingSpotNet(64), ensemble=8, refine_steps=3, early_ensemble=2)
    method.network.batches.clear()  # (the constructor probed its outputs once)
    (estimate,) = method.estimate([image])
    # the first pass and the last step keep the 8 copies whose spread the curves read; the two early steps run 2
    assert method.network.batches == [8, 2, 2, 8]
    assert _angle(estimate.up, truth) < 1.0 and len(estimate.extra["refine_step_deg"]) == 3
    assert "early_ensemble=2" in repr(method)
    default = NetworkMethod(network=BatchCountingSpotNet(64), ensemble=4, refine_steps=2)
    default.network.batches.clear()
    default.estimate([image])
    assert default.network.batches == [4, 4, 4]
    with pytest.raises(ValueError, match="early_ensemble"):
        NetworkMethod(network=SpotNet(64), refine_steps=2, early_ensemble=0)
    # the benchmark's row spec names the same switches
    assert row_switches("network:e8r2p4") == ("network", {"ensemble": 8, "refine_steps": 2, "early_ensemble": 4})
    assert row_switches("hybrid:e1r0") == ("hybrid", {"ensemble": 1, "refine_steps": 0})
    assert row_switches("default") == ("hybrid", {}) and row_switches("vp") == ("vp", {})
    with pytest.raises(ValueError, match="e8r2p4"):
        row_switches("network:p4e8")


def test_robust_mean_ignores_an_outlier() -> None:
    u = np.array([0.0, 0.0, 1.0])
    vectors = np.stack([_offset(u, 1.0, k) for k in range(7)] + [_offset(u, 60.0, 99)])
    mean, spread = robust_mean(vectors)
    assert _angle(mean, u) < 0.5
    assert 0.5 < spread < 2.0
    plain = vectors.sum(0)
    assert _angle(plain, u) > 3 * _angle(mean, u)  # the plain mean is pulled away


# -- hybrid: the global line evidence picked and oriented by the prior ----------------------------------------------
@functools.lru_cache(maxsize=8)
def _scene(index: int, kind: str) -> torch.Tensor:
    return torch.from_numpy(render(index, height=256, kind=kind)).permute(2, 0, 1)[None].float() / 255.0


def _tilted(index: int, kind: str, pitch: float, roll: float) -> torch.Tensor:
    return tilt(_scene(index, kind), pitch, roll)[0]


def _tilted_uint8(index: int, kind: str, pitch: float, roll: float) -> np.ndarray:
    """:func:`_tilted` as the uint8 H×W×3 RGB panorama a method reads."""
    return (_tilted(index, kind, pitch, roll).permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)


def _prior(gt: tuple[float, float], degrees: float, seed: int) -> tuple[float, float]:
    u = _offset(up_vector(*gt).double().numpy(), degrees, seed)
    return tuple(up_vector_to_angles(torch.as_tensor(u)).tolist())


@pytest.mark.parametrize("offset", [10.0, 20.0, 30.0])
def test_hybrid_uses_clear_lines_with_a_prior_far_off(offset: float) -> None:
    # Indoor rooms with clear verticals: the answer must come from the lines, not the prior, and be exact.
    for k, (index, gt) in enumerate([(0, (12.0, -8.0)), (1, (-20.0, 15.0)), (5, (5.0, 25.0))]):
        prior = _prior(gt, offset, seed=k)
        hybrid = refine_with_prior(_tilted(index, "indoor", *gt), *prior, prior_sigma_deg=offset)
        assert not hybrid.fallback and hybrid.source != "prior", (index, offset)
        assert _angle(hybrid.up, up_vector(*gt).double().numpy()) < 1.0, (index, offset)


def test_hybrid_settles_the_axis_confusion_beyond_45_degrees() -> None:
    gt = (0.0, -60.0)
    image = _tilted(2, "indoor", *gt)
    alone = estimate_up(image)
    assert alone is None or _angle(alone.up, up_vector(*gt).double().numpy()) > 45.0, "not a hard case any more"
    hybrid = refine_with_prior(image, *_prior(gt, 20.0, seed=3), prior_sigma_deg=20.0)
    assert not hybrid.fallback
    assert _angle(hybrid.up, up_vector(*gt).double().numpy()) < 1.0


@pytest.mark.parametrize("gt", [(88.0, 10.0), (-10.0, 89.0), (89.5, -89.5)])
def test_hybrid_orients_by_the_prior_near_90_degrees(gt: tuple[float, float]) -> None:
    # Near ±90° the up vector's z component is ~0: a sign chosen by z flips the answer by ~180°.
    prior = _prior(gt, 5.0, seed=1)
    hybrid = refine_with_prior(_tilted(0, "indoor", *gt), *prior, prior_sigma_deg=5.0)
    truth = up_vector(*gt).double().numpy()
    assert _angle(hybrid.up, truth) < 2.0
    np.testing.assert_allclose(hybrid.up, up_vector(hybrid.pitch, hybrid.roll).double().numpy(), atol=1e-6)


def test_a_strong_manhattan_frame_corrects_a_wrong_but_sure_prior() -> None:
    # A prior 30° off that claims σ = 1° (radius 10°): a complete Manhattan frame still answers, since its other
    # axes lie 90° away; without that frame the radius would hold.
    gt = (10.0, -5.0)
    prior = _prior(gt, 30.0, seed=2)
    hybrid = refine_with_prior(_tilted(4, "indoor", *gt), *prior, prior_sigma_deg=1.0)
    assert not hybrid.fallback and _angle(hybrid.up, up_vector(*gt).double().numpy()) < 1.0
    beyond = _prior(gt, 50.0, seed=2)  # beyond max_radius_deg: never
    far = refine_with_prior(_tilted(4, "indoor", *gt), *beyond, prior_sigma_deg=1.0)
    assert _angle(far.up, up_vector(*beyond).double().numpy()) <= 45.0 + 1e-6


def test_hybrid_falls_back_to_the_prior_without_evidence() -> None:
    hybrid = refine_with_prior(np.full((256, 512, 3), 128, np.uint8), 12.0, -7.0)
    assert hybrid.fallback and hybrid.source == "prior" and hybrid.confidence == 0.0
    assert (hybrid.pitch, hybrid.roll) == (12.0, -7.0)


def test_hybrid_method_never_declines_and_keeps_the_prior_without_lines() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    hybrid = HybridMethod(NetworkMethod(network=SpotNet(64), ensemble=2))
    (estimate,) = hybrid.estimate([image])
    assert estimate.answered and estimate.source == "prior"
    assert _angle(estimate.up, up_vector(20.0, 10.0).double().numpy()) < 1.0
    (declined,) = LineMethod().estimate([image])
    assert not declined.answered and declined.source == "declined"


# -- building and calibration ---------------------------------------------------------------------------------------
def test_methods_build_from_their_config_files() -> None:
    assert isinstance(build_method("vp"), LineMethod)
    assert method_config("hybrid")["prior"]["_target_"] == "upright.methods.NetworkMethod"
    with pytest.raises(ValueError, match="training-free"):
        build_method("vp", ensemble=4)
    with pytest.raises(ValueError, match="choose one of"):
        build_method("nope")


def test_identity_baseline_answers_upright_and_the_system_leaves_its_images_as_they_are() -> None:
    from upright.systems.method import MethodSystem

    estimates = build_method("identity").estimate([np.zeros((8, 16, 3), np.uint8)] * 2)
    assert [(e.pitch, e.roll, e.source) for e in estimates] == [(0.0, 0.0, "identity")] * 2
    tilted = torch.rand(2, 3, 8, 16)
    torch.testing.assert_close(MethodSystem.corrected(tilted, torch.zeros(2, 2), [0, 1]), tilted)
    flipped = MethodSystem.corrected(tilted, torch.tensor([[0.0, 180.0], [0.0, 180.0]]), [1])
    torch.testing.assert_close(flipped[0], tilted[0])  # declined: unchanged
    torch.testing.assert_close(flipped[1], tilted[1].flip(-2).flip(-1), atol=1e-5, rtol=0)  # 180° roll: (x, -y, -z)


def test_isotonic_is_the_least_squares_monotone_fit() -> None:
    values = np.array([0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0])
    fit = isotonic(values)
    assert np.all(np.diff(fit) >= 0)
    # brute force: pool-adjacent-violators reaches the least squares among monotone step fits tried
    np.testing.assert_allclose(fit, [0.0, 0.5, 0.5, 2 / 3, 2 / 3, 2 / 3, 1.0])


def test_calibration_curve_is_monotone_and_round_trips(tmp_path) -> None:
    rng = np.random.default_rng(0)
    scores = rng.uniform(0, 1, 400)
    errors = rng.exponential(1.0, 400) * (12.0 * (1.0 - scores) + 0.5)  # surer → smaller errors
    curve = fit_curve(scores, errors)
    assert np.all(np.diff(curve.probability) >= 0) and np.all(np.diff(curve.median_error) <= 0)
    assert curve(0.95)[0] > curve(0.05)[0]
    calibration = Calibration({"manhattan": curve}, "test")
    loaded = Calibration.load(calibration.save(tmp_path / "c.json"))
    assert loaded("manhattan", 0.3) == pytest.approx(calibration("manhattan", 0.3))
    assert Calibration()("network", -2.0)[1] == pytest.approx(5.0)  # uncalibrated default σ = 2 + 1.5·spread
    with pytest.raises(ValueError, match="not a calibration file"):
        Calibration.load(tmp_path / "missing.json")


def test_vp_config_overrides_reach_the_hybrid() -> None:
    method = HybridMethod(NetworkMethod(network=SpotNet(64)), vp={"inlier_deg": 2.0})
    assert method.config == VPConfig(inlier_deg=2.0)


@pytest.mark.parametrize("index", [0, 1, 2])
def test_skyline_recovers_the_tilt_of_an_open_landscape(index: int) -> None:
    from upright.classical.skyline import skyline_up

    gt = (12.0, -9.0)
    scene = torch.from_numpy(render(index, height=256, kind="sparse")).permute(2, 0, 1)[None].float() / 255.0
    image = (tilt(scene, *gt)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    truth = up_vector(*gt).double().numpy()
    result = skyline_up(image, _offset(truth, 8.0, seed=index))
    assert result is not None and _angle(result.up, truth) < 0.5 and result.rms_deg <= 0.6
    flat = skyline_up(np.full((256, 512, 3), 90, np.uint8), truth)
    assert flat is None  # no boundary: declines


class FixedPrior(Method):
    """A prior method that answers one up vector with a given confidence and σ."""

    def __init__(self, up: np.ndarray, confidence: float, sigma: float, extra: dict | None = None) -> None:
        self.up, self.confidence_value, self.sigma, self.extra = up, confidence, sigma, extra or {}

    def estimate(self, images):
        return [
            Estimate.from_up(
                self.up, confidence=self.confidence_value, sigma_deg=self.sigma, source="network", extra=self.extra
            )
            for _ in images
        ]


def test_an_unsure_prior_yields_to_a_sure_nearly_upright_line_answer() -> None:
    gt = (15.0, -10.0)
    image = _tilted_uint8(0, "indoor", *gt)
    truth = up_vector(*gt).double().numpy()
    wrong = _offset(truth, 50.0, seed=4)  # beyond every radius: only the zenith rule can fix it
    (unsure,) = HybridMethod(FixedPrior(wrong, confidence=0.2, sigma=5.0)).estimate([image])
    assert _angle(unsure.up, truth) < 1.0 and unsure.source == "manhattan"
    (sure,) = HybridMethod(FixedPrior(wrong, confidence=0.9, sigma=5.0)).estimate([image])
    assert _angle(sure.up, wrong) < 1e-6 and sure.source == "prior"  # a sure prior is not overruled
    (off,) = HybridMethod(FixedPrior(wrong, 0.2, 5.0), zenith_rule_deg=None).estimate([image])
    assert off.source == "prior"


def test_the_zenith_rule_does_not_take_a_horizontal_axis_of_a_steeply_tilted_camera() -> None:
    # Tilted 60°/60° (about 76° in all), a horizontal axis of the room lies 20° from the camera's zenith, where
    # the line method alone takes it for the vertical. A prior 8° off, unsure, must not yield to it.
    gt = (60.0, 60.0)
    image = _tilted_uint8(0, "indoor", *gt)
    truth = up_vector(*gt).double().numpy()
    (alone,) = LineMethod().estimate([image])
    assert alone.answered and _angle(alone.up, truth) > 80.0 and alone.up[2] > math.cos(math.radians(30.0))
    prior = FixedPrior(_offset(truth, 8.0, seed=3), confidence=0.2, sigma=5.0)
    (guarded,) = HybridMethod(prior).estimate([image])
    assert _angle(guarded.up, truth) < 1.0 and guarded.source == "manhattan"
    (unguarded,) = HybridMethod(prior, zenith_rule_max_turn_deg=180.0).estimate([image])
    assert _angle(unguarded.up, truth) > 80.0


def test_the_hybrid_can_seek_the_lines_around_the_unrefined_answer_first() -> None:
    # first_centre="initial": the refined answer walked 50° off and is sure (no radius, no zenith rule reaches the
    # truth from it); the unrefined ensemble answer, 20° off with a wide σ, admits the true vertical. Without
    # lines the refined answer is the one kept.
    gt = (15.0, -10.0)
    image = _tilted_uint8(0, "indoor", *gt)
    truth = up_vector(*gt).double().numpy()
    refined, initial = _offset(truth, 50.0, seed=4), _offset(truth, 20.0, seed=5)
    extra = {"initial_up": initial.tolist(), "initial_confidence": 0.3, "initial_sigma_deg": 10.0}
    (first,) = HybridMethod(FixedPrior(refined, 0.9, 3.0, extra), first_centre="initial").estimate([image])
    assert _angle(first.up, truth) < 1.0 and first.source == "manhattan"
    assert _angle(up_vector(first.extra["prior_pitch"], first.extra["prior_roll"]).double().numpy(), initial) < 1e-3
    (refined_only,) = HybridMethod(FixedPrior(refined, 0.9, 3.0, extra), first_centre="none").estimate([image])
    assert refined_only.source == "prior" and _angle(refined_only.up, refined) < 1e-6
    flat = np.full((256, 512, 3), 128, np.uint8)
    (kept,) = HybridMethod(FixedPrior(refined, 0.9, 3.0, extra), first_centre="initial").estimate([flat])
    assert kept.source == "prior" and _angle(kept.up, refined) < 1e-6
    with pytest.raises(ValueError, match="first_centre"):
        HybridMethod(FixedPrior(refined, 0.9, 3.0, extra), first_centre="unrefined")


def test_the_hybrid_seeks_the_lines_first_around_the_refined_answer_with_the_unrefined_sigma() -> None:
    # The default (first_centre="wide"). Every candidate counts as weak evidence here (prior_weak_strength 2), so
    # it may answer only within 2σ of the centre: 6° of the sure refined answer (σ 3°, 12° off the truth) shuts
    # the true vertical out, 20° of the same answer with the unrefined σ (10°) admits it; around the unrefined
    # answer itself (40° off) nothing qualifies and the refined answer is kept.
    gt = (15.0, -10.0)
    image = _tilted_uint8(0, "indoor", *gt)
    truth = up_vector(*gt).double().numpy()
    refined, initial = _offset(truth, 12.0, seed=4), _offset(truth, 40.0, seed=5)
    extra = {"initial_up": initial.tolist(), "initial_confidence": 0.6, "initial_sigma_deg": 10.0}
    weak = {"prior_weak_strength": 2.0}
    (wide,) = HybridMethod(FixedPrior(refined, 0.9, 3.0, extra), vp=weak).estimate([image])
    assert _angle(wide.up, truth) < 1.0 and wide.source == "manhattan"
    centre = up_vector(wide.extra["prior_pitch"], wide.extra["prior_roll"]).double().numpy()
    assert _angle(centre, refined) < 1e-3 and wide.extra["prior_sigma_deg"] == 10.0
    for first_centre in ("initial", "none"):
        (kept,) = HybridMethod(FixedPrior(refined, 0.9, 3.0, extra), vp=weak, first_centre=first_centre).estimate(
            [image]
        )
        assert kept.source == "prior" and _angle(kept.up, refined) < 1e-6, first_centre


def test_a_refining_network_method_keeps_its_unrefined_answer() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    (refined,) = NetworkMethod(network=SpotNet(64), ensemble=2, refine_steps=1).estimate([image])
    (single,) = NetworkMethod(network=SpotNet(64), ensemble=2).estimate([image])
    assert "initial_up" not in single.extra
    np.testing.assert_allclose(refined.extra["initial_up"], single.up, atol=1e-9)
    assert 0.0 <= refined.extra["initial_confidence"] <= 1.0 and refined.extra["initial_sigma_deg"] > 0
    assert refined.extra["refine_move_deg"] == pytest.approx(_angle(refined.up, single.up), abs=1e-6)


class BiasedSpotNet(SpotNet):
    """SpotNet answering 8° too much pitch: a network with a bias of its own."""

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        angles = super().forward(erp, cube)["angles"]
        return {"angles": angles + torch.tensor([8.0, 0.0])}


def test_a_refiner_network_estimates_the_residual_of_the_refinement_steps() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    truth = up_vector(20.0, 10.0).double().numpy()
    own = NetworkMethod(network=BiasedSpotNet(64), refine_steps=1)
    assert own.refiner is own  # "auto" with a network that is not the shipped one: refine with itself
    refined = NetworkMethod(network=BiasedSpotNet(64), refine_steps=1, refiner=SpotNet(64))
    (biased,), (exact,) = own.estimate([image]), refined.estimate([image])
    assert _angle(biased.up, truth) > 6.0  # its own bias comes back in the residual
    assert _angle(exact.up, truth) < 1.0  # the refiner reads the residual of the biased answer exactly
    assert _angle(exact.extra["initial_up"], truth) > 6.0  # the unrefined answer is the first network's
    assert "refiner=" in repr(refined)


def test_an_answer_the_refinement_moved_far_is_not_reported_as_sure() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    answers = {}
    for cap in (None, 5.0, 12.0):  # the refiner moves the biased answer by about 8°
        method = NetworkMethod(network=BiasedSpotNet(64), refine_steps=1, refiner=SpotNet(64), far_move_deg=cap)
        (answers[cap],) = method.estimate([image])
    move = answers[None].extra["refine_move_deg"]
    assert 6.0 < move < 10.0 and answers[None].confidence > 0.6
    assert answers[5.0].confidence == pytest.approx(0.5)  # moved further than the cap: at most 0.5
    assert answers[12.0].confidence == pytest.approx(answers[None].confidence)
    np.testing.assert_allclose(answers[5.0].up, answers[None].up)  # the answer itself is unchanged


def test_the_skyline_candidate_can_answer_in_the_hybrid() -> None:
    # A line-less open landscape: with the skyline on, the hybrid answers from it (its support is the arc the
    # boundary covers, not its [0, 1] strength, which never met the support bar); off (the default), the prior.
    from upright.classical.skyline import SkylineConfig

    gt = (12.0, -9.0)
    scene = torch.from_numpy(render(1, height=256, kind="sparse")).permute(2, 0, 1)[None].float() / 255.0
    image = (tilt(scene, *gt)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    truth = up_vector(*gt).double().numpy()
    prior = _offset(truth, 3.0, seed=1)
    (sky,) = HybridMethod(FixedPrior(prior, 0.8, 3.0), skyline=SkylineConfig()).estimate([image])
    assert sky.source == "skyline" and _angle(sky.up, truth) < 0.5
    (default,) = HybridMethod(FixedPrior(prior, 0.8, 3.0)).estimate([image])
    assert default.source == "prior"


class FieldSpotNet(SpotNet):
    """SpotNet's up vector written as an up field (what the up-field head predicts), at a quarter size."""

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        from upright.geometry import up_field

        angles = super().forward(erp, cube)["angles"].double()
        up = up_vector(angles[:, 0], angles[:, 1])
        h, w = erp.shape[-2:]
        return {"angles": torch.zeros_like(angles).float(), "field": up_field(up, h // 4, w // 4).float()}


def test_the_network_method_reads_the_up_field_when_the_network_has_one() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    truth = up_vector(20.0, 10.0).double().numpy()
    field = NetworkMethod(network=FieldSpotNet(64))
    assert field.readout == "field" and _angle(field.estimate([image])[0].up, truth) < 1.0
    angle = NetworkMethod(network=FieldSpotNet(64), readout="angle")  # the (zero) angle output of the same net
    assert _angle(angle.estimate([image])[0].up, np.array([0.0, 0.0, 1.0])) < 1e-6
    with pytest.raises(ValueError, match="readout='field' is not available"):
        NetworkMethod(network=SpotNet(64), readout="field")


def test_benchmark_real_scores_every_image_of_several_folders(tmp_path) -> None:
    # `upright benchmark real --root A,B --split all`: every image of both folders, indoor/outdoor from the
    # SOURCES.md table of each, one tilt per image and range; the line method finds clean rooms within 2°.
    from PIL import Image

    from upright.benchmarks.real import default_arguments, run

    for folder, indices in (("a", (0, 1)), ("b", (2,))):
        (tmp_path / folder).mkdir()
        rows = []
        for k in indices:
            Image.fromarray(render(k, height=128, kind="indoor")).save(tmp_path / folder / f"room_{k}.png")
            rows.append(f"| room_{k}.png | indoor |")
        (tmp_path / folder / "SOURCES.md").write_text("| file | in/out |\n|---|---|\n" + "\n".join(rows) + "\n")
    args = default_arguments()
    args.root, args.split, args.rows = f"{tmp_path / 'a'},{tmp_path / 'b'}", "all", "vp"
    args.ranges, args.seeds, args.height = "20", 1, 128
    result = run(args)
    assert result["samples"] == 3
    scores = result["rows"]["vp"]
    assert scores["all@±20"]["n"] == 3 and scores["indoor@±20"]["n"] == 3
    assert scores["all@±20"]["acc@2"] == 1.0
    assert sum(b["n"] for b in scores["reliability"]) == 3
    (tmp_path / "a" / "SPLITS.md").write_text("## dev\n- room_1\n")
    args.root, args.split, args.ranges = str(tmp_path / "a"), "dev", "20,40"
    args.per_sample = str(tmp_path / "answers.jsonl")
    assert run(args)["samples"] == 2
    # --per-sample: one line per row and sample, which `upright benchmark compare` pairs
    records = [json.loads(line) for line in (tmp_path / "answers.jsonl").read_text().splitlines()]
    assert [(r["row"], r["name"], r["range"], r["seed"]) for r in records] == [
        ("vp", "room_1", 20, 0),
        ("vp", "room_1", 40, 0),
    ]
    for r in records:  # a declined sample: no angles, error 180
        truth = up_vector(r["gt_pitch"], r["gt_roll"]).double().numpy()
        if r["pitch"] is None:
            assert r["error_deg"] == 180.0 and r["source"] == "declined"
        else:
            found = up_vector(r["pitch"], r["roll"]).double().numpy()
            assert _angle(found, truth) == pytest.approx(r["error_deg"], abs=1e-3)  # float32 up vectors
    assert any(r["pitch"] is not None for r in records)
    args.per_sample, args.ranges = None, "20"
    # the calibration fit gives the refining network's unrefined answers a curve of their own
    from upright.methods.calibration import network_row

    args.rows, args.fit_calibration = network_row(), str(tmp_path / "calibration.json")
    run(args)
    curves = Calibration.load(tmp_path / "calibration.json").curves
    assert {"network", "network_initial"} <= set(curves) and curves["network_initial"].samples == 1


def test_benchmark_real_replays_the_hybrid_on_recorded_priors(tmp_path, monkeypatch) -> None:
    # --prior-records: the default row scored on the stored network:e8r1 answers, without running the network,
    # gives the answers the default gave with the network (the prior's whole estimate is in the records)
    from PIL import Image

    from upright.benchmarks.real import default_arguments, run
    from upright.methods import NetworkMethod

    (tmp_path / "a").mkdir()
    for k, kind in ((0, "indoor"), (1, "outdoor")):
        Image.fromarray(render(k, height=128, kind=kind)).save(tmp_path / "a" / f"{kind}_{k}.png")
    args = default_arguments()
    args.root, args.split, args.ranges, args.seeds, args.height = str(tmp_path / "a"), "all", "30", 1, 128
    args.rows, args.per_sample = "network:e8r1,default", str(tmp_path / "recorded.jsonl")
    run(args)
    recorded = [json.loads(line) for line in (tmp_path / "recorded.jsonl").read_text().splitlines()]
    assert all("up" in r and "initial_up" in r for r in recorded if r["row"] == "network:e8r1")

    def no_network(self, images):
        raise AssertionError("the replay ran the network")

    monkeypatch.setattr(NetworkMethod, "estimate", no_network)
    args.rows, args.per_sample, args.prior_records = "default", str(tmp_path / "replayed.jsonl"), args.per_sample
    run(args)
    replayed = [json.loads(line) for line in (tmp_path / "replayed.jsonl").read_text().splitlines()]
    original = [r for r in recorded if r["row"] == "default"]
    keys = ("name", "pitch", "roll", "confidence", "source", "score", "error_deg", "initial_error_deg")
    assert [{k: r[k] for k in keys} for r in replayed] == [{k: r[k] for k in keys} for r in original]
    args.prior_row = "vp"  # a row the file does not hold
    with pytest.raises(ValueError, match="no records of row 'vp'"):
        run(args)


def test_reliability_bins_count_the_answers_of_each_confidence() -> None:
    from upright.benchmarks.real import reliability

    confidence = np.array([0.1, 0.6, 0.65, 0.95, 1.0, 0.9])
    errors = np.array([10.0, 1.0, 3.0, 6.0, 0.5, 180.0])  # 180: declined
    bins = {(b["low"], b["high"]): b for b in reliability(confidence, errors)}
    assert [b["n"] for b in bins.values()] == [1, 2, 0, 0, 3]
    assert bins[(0.5, 0.7)]["acc@2"] == 0.5 and bins[(0.5, 0.7)]["acc@5"] == 1.0
    assert bins[(0.5, 0.7)]["confidence"] == pytest.approx(0.625)
    assert bins[(0.9, 1.0)]["acc@5"] == pytest.approx(1 / 3)  # 1.0 belongs to the closed last bin, 0.9 to it too
    assert bins[(0.7, 0.8)]["acc@2"] is None
    with pytest.raises(ValueError, match="differ in shape"):
        reliability(confidence, errors[:2])


def test_the_unrefined_answer_reads_its_own_calibration_curve() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    refined_curve, initial_curve = (
        Curve([-1.0, 0.0], [0.9, 0.9], [1.0, 1.0]),
        Curve([-1.0, 0.0], [0.2, 0.2], [9.0, 9.0]),
    )
    both = Calibration({"network": refined_curve, "network_initial": initial_curve})
    (estimate,) = NetworkMethod(network=SpotNet(64), ensemble=2, refine_steps=1, calibration=both).estimate([image])
    assert estimate.confidence == pytest.approx(0.9) and estimate.extra["initial_confidence"] == pytest.approx(0.2)
    assert estimate.extra["initial_sigma_deg"] == pytest.approx(9.0) and "initial_score" in estimate.extra
    only = Calibration({"network": refined_curve})  # an older calibration file: the network curve for both
    (estimate,) = NetworkMethod(network=SpotNet(64), ensemble=2, refine_steps=1, calibration=only).estimate([image])
    assert estimate.extra["initial_confidence"] == pytest.approx(0.9)


class LutSpotNet(SpotNet):
    """SpotNet's tilt written as a LUT beside a (zero) angle output: a network with both heads."""

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        from upright.geometry import upright_lut

        angles = super().forward(erp, cube)["angles"].double()
        lut = upright_lut(angles[:, 0], angles[:, 1], erp.shape[-2] // 4, erp.shape[-1] // 4).float()
        return {"angles": torch.zeros_like(angles).float(), "lut": lut}


def test_readout_lut_reads_the_lut_of_a_network_with_both_heads() -> None:
    upright = _zenith_dot(64)
    image = (tilt(upright, 20.0, 10.0)[0].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    truth = up_vector(20.0, 10.0).double().numpy()
    (lut,) = NetworkMethod(network=LutSpotNet(64), readout="lut").estimate([image])
    assert _angle(lut.up, truth) < 1.0
    (angle,) = NetworkMethod(network=LutSpotNet(64)).estimate([image])  # auto: the angle head
    assert _angle(angle.up, np.array([0.0, 0.0, 1.0])) < 1e-6


def _frame_scene_with_sure_lines() -> tuple[np.ndarray, np.ndarray, Calibration]:
    """(a tilted indoor scene as uint8, its true up, a calibration that rates every Manhattan answer 0.9)."""
    gt = (15.0, -10.0)
    image = _tilted_uint8(0, "indoor", *gt)
    truth = up_vector(*gt).double().numpy()
    return image, truth, Calibration({"manhattan": Curve([0.0, 1.0], [0.9, 0.9], [1.0, 1.0])})


def test_a_line_answer_far_from_the_prior_is_never_reported_as_sure() -> None:
    # The lines are right and the prior 13° off (σ 5°): the answer is taken, but a line answer beyond 2σ of its
    # prior is what a wrong axis looks like too, so its confidence is capped; near the prior it is not.
    image, truth, sure = _frame_scene_with_sure_lines()
    far = FixedPrior(_offset(truth, 13.0, seed=2), confidence=0.9, sigma=5.0)
    (capped,) = HybridMethod(far, calibration=sure).estimate([image])
    assert capped.source == "manhattan" and _angle(capped.up, truth) < 1.0 and capped.confidence == 0.5
    (uncapped,) = HybridMethod(far, calibration=sure, far_confidence=None).estimate([image])
    assert uncapped.confidence == pytest.approx(0.9)
    near = FixedPrior(_offset(truth, 3.0, seed=2), confidence=0.9, sigma=5.0)
    (kept,) = HybridMethod(near, calibration=sure).estimate([image])
    assert kept.source == "manhattan" and kept.confidence == pytest.approx(0.9)


def test_a_weak_line_answer_away_from_the_prior_is_not_reported_as_sure() -> None:
    # 8° from a prior of σ 5° is inside the far rule's 2σ; a weak answer there is capped all the same (here every
    # answer counts as weak: weak_score 1.0), a weak one 3° from the prior and a strong one 8° away are not.
    image, truth, sure = _frame_scene_with_sure_lines()
    away = FixedPrior(_offset(truth, 8.0, seed=2), confidence=0.9, sigma=5.0)
    (weak,) = HybridMethod(away, calibration=sure, weak_score=1.0).estimate([image])
    assert weak.source == "manhattan" and _angle(weak.up, truth) < 1.0 and weak.confidence == 0.5
    assert weak.extra["prior_turn_deg"] == pytest.approx(8.0, abs=1.0)
    (strong,) = HybridMethod(away, calibration=sure, weak_score=0.0).estimate([image])
    assert strong.confidence == pytest.approx(0.9)
    near = FixedPrior(_offset(truth, 3.0, seed=2), confidence=0.9, sigma=5.0)
    (kept,) = HybridMethod(near, calibration=sure, weak_score=1.0).estimate([image])
    assert kept.confidence == pytest.approx(0.9)


def test_refine_with_prior_is_the_hybrid_method_on_a_given_prior() -> None:
    # One hybrid, two doors: the functional form answers exactly as HybridMethod over the same prior.
    from upright.methods import GivenPrior

    gt = (12.0, -8.0)
    image = _tilted(0, "indoor", *gt)
    prior = _prior(gt, 10.0, seed=0)
    given = Estimate.from_angles(*prior, confidence=1.0, sigma_deg=10.0, source="prior")
    estimate = HybridMethod(GivenPrior(given)).estimate([image])[0]
    result = refine_with_prior(image, *prior, prior_sigma_deg=10.0)
    assert estimate.source == result.source != "prior"
    np.testing.assert_allclose(estimate.up, result.up, atol=1e-9)
