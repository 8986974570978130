"""Confidence with ``--ensemble 1``: the two-view score (the image and one exact copy) differs per image."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from upright.methods import NetworkMethod
from upright.methods.calibration import Calibration, Curve
from upright.methods.network import TWO_VIEW_SOURCE


class BrightnessNet(torch.nn.Module):
    """Answers pitch = 40° × mean brightness, roll 0, whatever the view: blind to mirrors and yaw turns, so its
    two views disagree by exactly the transform between them (a half turn and a mirror: 2·pitch)."""

    img_height = 16

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        pitch = erp.mean(dim=(1, 2, 3)) * 40.0
        return {"angles": torch.stack([pitch, torch.zeros_like(pitch)], -1)}


def _images(levels: list[int]) -> list[np.ndarray]:
    return [np.full((16, 32, 3), level, np.uint8) for level in levels]


def test_two_view_score_is_the_disagreement_mapped_back() -> None:
    method = NetworkMethod(network=BrightnessNet(), ensemble=1)
    estimates = method.estimate(_images([51, 102, 204]))
    pitches = [40.0 * level / 255 for level in (51, 102, 204)]
    for estimate, pitch in zip(estimates, pitches, strict=True):
        assert estimate.pitch == pytest.approx(pitch, abs=1e-4)  # the answer: the image's own
        assert estimate.extra["two_view_deg"] == pytest.approx(2 * pitch, abs=1e-3)
        assert estimate.extra["score"] == pytest.approx(-2 * pitch, abs=1e-3)
    assert len({round(e.confidence, 6) for e in estimates}) == 3  # no longer one confidence for every image
    plain = NetworkMethod(network=BrightnessNet(), ensemble=1, two_view=False).estimate(_images([51, 102, 204]))
    assert [e.pitch for e in plain] == pytest.approx([e.pitch for e in estimates])  # answers unchanged
    assert len({e.confidence for e in plain}) == 1


def test_two_view_answers_read_their_own_curve() -> None:
    curve = Curve([-20.0, 0.0], [0.1, 0.9], [10.0, 1.0], 10)
    calibration = Calibration({TWO_VIEW_SOURCE: curve, "network": Curve([-20.0, 0.0], [0.5, 0.5], [3.0, 3.0])})
    single = NetworkMethod(network=BrightnessNet(), ensemble=1, calibration=calibration).estimate(_images([0]))[0]
    assert single.confidence == pytest.approx(0.9)  # pitch 0: the views agree
    ensembled = NetworkMethod(network=BrightnessNet(), ensemble=2, calibration=calibration).estimate(_images([0]))[0]
    assert ensembled.confidence == pytest.approx(0.5)  # the ensemble's spread keeps the network curve
