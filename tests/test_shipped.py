"""The weights shipped in the package: load safely, recover known tilts, serve as the default, calibrated."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch
from scipy.stats import spearmanr

from upright import Corrector
from upright.geometry import tilt, up_vector
from upright.methods import Calibration, NetworkMethod
from upright.synthetic import render
from upright.weights import shipped_calibration, shipped_refiner, shipped_weights


@functools.lru_cache(maxsize=2)
def _samples(n: int = 24, height: int = 128, limit: float = 30.0) -> tuple[list[np.ndarray], np.ndarray]:
    """Held-out synthetic scenes (seed 7, never trained on: training used seed 0) with known tilts in ±limit°."""
    rng = np.random.default_rng(3)
    images, ups = [], []
    for k in range(n):
        upright = torch.from_numpy(render(k, seed=7, height=height)).permute(2, 0, 1)[None].float() / 255.0
        pitch, roll = (float(v) for v in rng.uniform(-limit, limit, 2))
        tilted = tilt(upright, pitch, roll)[0].clamp(0, 1).mul(255).round().to(torch.uint8)
        images.append(tilted.permute(1, 2, 0).numpy().copy())
        ups.append(up_vector(pitch, roll).double().numpy())
    return images, np.stack(ups)


def _errors(estimates, ups: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.einsum("bi,bi->b", np.stack([e.up for e in estimates]), ups), -1, 1)))


def test_shipped_weights_are_small_plain_data_and_recover_known_tilts() -> None:
    path = shipped_weights()
    assert path.stat().st_size <= 25 * 2**20
    data = torch.load(path, map_location="cpu", weights_only=True)  # no pickled code
    assert set(data) == {"state_dict", "hyper_parameters"}
    assert all(isinstance(v, torch.Tensor) for v in data["state_dict"].values())
    images, ups = _samples()
    errors = _errors(NetworkMethod(ensemble=1, refine_steps=0).estimate(images), ups)
    assert np.median(errors) < 5.0, errors
    assert (errors < 10.0).mean() >= 0.8, errors


def test_the_shipped_refiner_is_small_plain_data_used_by_default_and_precise_near_upright() -> None:
    path = shipped_refiner()
    assert path is not None and sum(f.stat().st_size for f in path.parent.glob("*.pt")) <= 25 * 2**20
    data = torch.load(path, map_location="cpu", weights_only=True)
    assert set(data) == {"state_dict", "hyper_parameters"}
    method = NetworkMethod(ensemble=1, refine_steps=1)
    assert method.refiner is not method and method.refiner.source == str(path)
    assert NetworkMethod(ensemble=1, refine_steps=1, refiner="self").refiner.source == str(shipped_weights())
    # Nearly upright panoramas, which the refiner was fine-tuned for and the ±90°-trained network rarely saw.
    images, ups = _samples(limit=5.0)
    coarse = _errors(NetworkMethod(ensemble=1, refine_steps=0).estimate(images), ups)
    fine = _errors(method.refiner.estimate(images), ups)
    assert np.median(fine) < np.median(coarse), (np.median(fine), np.median(coarse))


def test_the_default_corrector_needs_no_checkpoint() -> None:
    corrector = Corrector()
    assert corrector.method.name == "hybrid" and corrector.source == str(shipped_weights())
    images, ups = _samples()
    result = corrector.predict(images[0])
    assert result.image.shape == images[0].shape and 0.0 <= result.confidence <= 1.0
    assert result.extra["source"] in ("manhattan", "horizon", "prior")
    assert np.degrees(np.arccos(np.clip(result.up @ ups[0], -1, 1))) < 5.0


def test_shipped_calibration_loads_and_is_monotone() -> None:
    calibration = Calibration.load(shipped_calibration())
    assert {"network", "manhattan"} <= set(calibration.curves)
    for curve in calibration.curves.values():
        assert np.all(np.diff(curve.scores) >= 0) and np.all(np.diff(curve.probability) >= -1e-12)


def test_confidence_is_monotone_with_error_on_a_synthetic_set() -> None:
    images, ups = _samples()
    estimates = NetworkMethod(ensemble=8, refine_steps=0).estimate(images)
    errors = _errors(estimates, ups)
    confidence = np.array([e.confidence for e in estimates])
    order = np.argsort(-confidence)
    thirds = np.array_split(errors[order], 3)  # surest third first
    medians = [float(np.median(t)) for t in thirds]
    assert medians[0] < medians[2], (medians, confidence[order])
    # Ranks, not thirds alone: the curve's top value is shared by the tightest ensembles (ties), among which
    # 2–2.5° errors are not told apart; a confidence unrelated to the error gives a rank correlation near 0.
    rho = spearmanr(confidence, errors).statistic
    assert rho < -0.3, (rho, medians)


@pytest.mark.parametrize("ensemble,refine", [(8, 0), (1, 1), (8, 1)])
def test_inference_switches_do_not_hurt_on_synthetic_scenes(ensemble: int, refine: int) -> None:
    images, ups = _samples()
    plain = _errors(NetworkMethod(ensemble=1, refine_steps=0).estimate(images), ups)
    switched = _errors(NetworkMethod(ensemble=ensemble, refine_steps=refine).estimate(images), ups)
    # The mean carries the large errors the switches are for; near 2–3° a refinement step adds the error of
    # resampling the corrected 128×256 input, so the median may move by a fraction of a degree.
    assert switched.mean() <= plain.mean() * 1.05 + 0.1, (plain.mean(), switched.mean())
    assert np.median(switched) <= np.median(plain) + 1.0, (np.median(plain), np.median(switched))
