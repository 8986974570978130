"""The training-free line method and the hybrid (a prior method's answer settled by the global line evidence).

:class:`HybridMethod` is the one hybrid; :func:`refine_with_prior` is its functional form for one panorama and a
given prior (pitch, roll, expected error), which ``upright benchmark classical`` scores.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from torch import Tensor

from upright.classical.skyline import SkylineConfig, skyline_up
from upright.classical.vp import (
    Candidate,
    VPConfig,
    VPResult,
    choose_with_prior,
    estimate_from_segments,
    prepare_segments,
)
from upright.methods.base import Estimate, Method
from upright.methods.calibration import Calibration

__all__ = ["GivenPrior", "HybridMethod", "LineMethod", "refine_with_prior"]


def _config(vp: VPConfig | Mapping[str, Any] | None) -> VPConfig:
    return vp if isinstance(vp, VPConfig) else VPConfig(**dict(vp or {}))


class LineMethod(Method):
    """Training-free: :func:`upright.classical.estimate_up` (vertical vanishing direction, horizon); declines
    (an unanswered :class:`Estimate`) when the evidence is weak.

    Args:
        vp: :class:`upright.classical.VPConfig` or its fields.
        calibration: maps the line confidence to P(error ≤ 5°) (default: the line confidence itself).
    """

    name = "vp"

    def __init__(self, vp: VPConfig | Mapping[str, Any] | None = None, calibration: Calibration | None = None) -> None:
        self.config = _config(vp)
        self.calibration = calibration or Calibration()

    def estimate(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        out = []
        for image in images:
            small, segs = prepare_segments(image, self.config)
            result = estimate_from_segments(small, segs, self.config)
            if result is None:
                out.append(Estimate.declined(extra={"segments": len(segs)}))
                continue
            confidence, sigma = self.calibration(result.source, result.confidence)
            out.append(
                Estimate.from_up(
                    result.up,
                    confidence=confidence,
                    sigma_deg=sigma,
                    source=result.source,
                    extra={"score": result.confidence, "inliers": result.inliers, "segments": result.segments},
                )
            )
        return out


#: the choices of :class:`HybridMethod`'s ``first_centre``
FIRST_CENTRES = ("wide", "initial", "none")


class HybridMethod(Method):
    """A prior method (the network) settled by the global line evidence (:func:`upright.classical.choose_with_prior`).

    The prior's expected error (``sigma_deg`` of its estimate) sets the acceptance radius around it
    (``clip(3σ, 10°, max_radius_deg)``); among the candidate verticals of the whole panorama inside it, the
    best-supported one near the prior answers, oriented by the prior. Without such a candidate the prior's
    own estimate is kept (``source="prior"``). It always answers.

    Args:
        prior: the method giving the prior (a :class:`~upright.methods.network.NetworkMethod`).
        vp: :class:`upright.classical.VPConfig` or its fields.
        max_radius_deg: the largest acceptance radius, degrees.
        skyline: :class:`upright.classical.skyline.SkylineConfig` (or its fields) of the sky/ground boundary
            candidate (open landscapes); ``None`` (the default) leaves that candidate out: on the trainable real
            sets it answered only where the horizon candidate already did, and was no better.
        zenith_rule_deg: when the prior is unsure (confidence < 0.5) and the line method alone answers surely
            (confidence ≥ 0.5) with a vertical within this angle of the camera's zenith, its answer is taken
            (:meth:`_zenith_rule`); ``None`` turns that off.
        zenith_rule_max_turn_deg: the zenith rule never moves the prior further than this. The rule's premise
            (within 45° of total tilt the axis nearest the zenith is the vertical) fails beyond 45°: a camera
            tilted more than 60° shows a horizontal axis of its frame within 30° of its zenith. Such an axis lies
            nearly perpendicular to a prior that is right, and no network prior measured on the real sets was
            off by more than 57°, so an answer this far from the prior is taken for a horizontal axis.
        first_centre: where a refining prior's line evidence is sought first, before its refined answer (it
            needs the unrefined ensemble answer of a refining :class:`~upright.methods.network.NetworkMethod`,
            ``extra["initial_up"]``, ``"initial_confidence"``, ``"initial_sigma_deg"``): ``"wide"`` — the refined
            answer with the unrefined answer's wider σ and its confidence (the refiner is the more precise
            network, and the wider radius still admits a true axis that the refined spread shuts out);
            ``"initial"`` — the unrefined answer itself (the default before 2026-12-21, from when the refinement
            ran on the prior's own, biased network); ``"none"`` — the refined answer only. The refined answer
            is the one kept when no line evidence qualifies.
        calibration: confidence curves of the line answers (default: the prior's calibration).
        far_confidence: the most confidence a line answer gets when it lies more than ``far_sigmas`` σ (and
            more than 5°) from the prior it was sought around. Such an answer is a candidate the prior did not
            predict — on real photos, a horizontal axis of a strong frame taken for the vertical at the calibrated
            0.70–0.78 of a sure line answer — so it must not be reported as sure; ``None`` turns the cap off.
        far_sigmas: how many of the prior's σ count as far.
        weak_score: a line answer scoring below this (its evidence strength times its agreement with the centre it
            was sought around) that lies more than ``weak_far_deg`` from the prior's final answer also gets at most
            ``far_confidence``. Out of fold on the trainable real sets (2026-12-20) such answers were within 5° on
            0.53 and held every answer more than 12° off that the far rule let through at confidence ≥ 0.7, while
            the stronger answers as far from the prior were within 5° on 0.96; ``None`` turns it off.
        weak_far_deg: how far from the prior's final answer a weak line answer counts as far, degrees.
    """

    name = "hybrid"

    def __init__(
        self,
        prior: Method,
        vp: VPConfig | Mapping[str, Any] | None = None,
        max_radius_deg: float = 45.0,
        skyline: SkylineConfig | Mapping[str, Any] | None = None,
        zenith_rule_deg: float | None = 30.0,
        zenith_rule_max_turn_deg: float = 70.0,
        first_centre: str = "wide",
        calibration: Calibration | None = None,
        far_confidence: float | None = 0.5,
        far_sigmas: float = 2.0,
        weak_score: float | None = 0.15,
        weak_far_deg: float = 6.0,
    ) -> None:
        self.prior = prior
        self.weak_score = weak_score
        self.weak_far_deg = float(weak_far_deg)
        self.far_confidence = far_confidence
        self.far_sigmas = float(far_sigmas)
        if first_centre not in FIRST_CENTRES:
            raise ValueError(f"first_centre={first_centre!r}: choose one of {FIRST_CENTRES}")
        self.first_centre = first_centre
        self.zenith_rule_deg = zenith_rule_deg
        self.zenith_rule_max_turn_deg = float(zenith_rule_max_turn_deg)
        self.skyline = skyline if isinstance(skyline, SkylineConfig | None) else SkylineConfig(**dict(skyline))
        self.network = getattr(prior, "network", None)
        self.config = _config(vp)
        self.max_radius_deg = float(max_radius_deg)
        self.calibration = calibration or getattr(prior, "calibration", None) or Calibration()

    def to(self, device: Any) -> HybridMethod:
        self.prior.to(device)
        return self

    def _zenith_rule(self, line_alone: Callable[[], Any], prior: Estimate, result: Any) -> Any:
        """The line method's own answer (no prior; ``line_alone()``, computed once per image) when it is sure,
        nearly upright and the prior is unsure.

        Within 45° of total tilt the line method's choice of the axis nearest the camera's zenith is exact,
        whatever the prior says; a network that is wrong and unsure (confidence < 0.5) must not override it.
        An answer more than ``zenith_rule_max_turn_deg`` from the prior is not taken (a horizontal axis of a
        camera tilted beyond 60°).
        """
        if self.zenith_rule_deg is None or prior.confidence >= 0.5:
            return None
        alone = line_alone()
        if alone is None or alone.confidence < 0.5 or alone.up[2] < np.cos(np.radians(self.zenith_rule_deg)):
            return None
        if float(alone.up @ prior.up) < np.cos(np.radians(self.zenith_rule_max_turn_deg)):
            return None
        if not result.fallback and float(np.degrees(np.arccos(np.clip(result.up @ alone.up, -1.0, 1.0)))) < 3.0:
            return None
        return alone

    def _centres(self, prior: Estimate) -> list[Estimate]:
        """Where the line evidence is sought, in order: the first centre of ``first_centre`` (when the prior has
        an unrefined answer), then the prior's final answer."""
        centres = [prior]
        if self.first_centre != "none" and "initial_up" in prior.extra:
            up = prior.up if self.first_centre == "wide" else np.asarray(prior.extra["initial_up"], dtype=np.float64)
            first = Estimate.from_up(
                up,
                confidence=float(prior.extra["initial_confidence"]),
                sigma_deg=float(prior.extra["initial_sigma_deg"]),
                source=prior.source,
            )
            centres.insert(0, first)
        return centres

    def _settle(
        self, image: np.ndarray, segs: Any, line_alone: Callable[[], Any], centre: Estimate
    ) -> tuple[Any, float]:
        """(the line choice around one centre, the σ it used); ``result.fallback`` when nothing qualified."""
        sigma = centre.sigma_deg if np.isfinite(centre.sigma_deg) else 10.0
        skyline = []
        if self.skyline is not None:
            sky = skyline_up(image, centre.up, self.skyline)
            if sky is not None:
                skyline.append(Candidate(sky.up, "skyline", sky.support, sky.points, sky.strength))
        result = choose_with_prior(segs, centre.up, sigma, self.max_radius_deg, self.config, skyline)
        alone = self._zenith_rule(line_alone, centre, result)
        return (alone if alone is not None else result), sigma

    def _far(self, agreement: float, sigma: float, score: float, turn: float) -> bool:
        """Whether a line answer is one the prior did not predict: more than ``far_sigmas`` σ (and 5°) from the
        centre it was sought around (``agreement``), or weak and more than ``weak_far_deg`` from the prior's final
        answer (``turn``)."""
        if self.far_confidence is None:
            return False
        if agreement > max(self.far_sigmas * sigma, 5.0):
            return True
        return self.weak_score is not None and score < self.weak_score and turn > self.weak_far_deg

    def estimate(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        priors = self.prior.estimate(images)
        return [self.answer(image, prior)[0] for image, prior in zip(images, priors, strict=True)]

    def answer(self, image: np.ndarray | Tensor, prior: Estimate) -> tuple[Estimate, VPResult | None]:
        """The hybrid's estimate for one panorama given its prior's estimate, and the line choice behind it
        (``fallback`` when the prior was kept; ``None`` when the prior declined and is passed on)."""
        if not prior.answered:
            return prior, None
        small, segs = prepare_segments(image, self.config)
        line_alone = functools.cache(functools.partial(estimate_from_segments, small, segs, self.config))
        for centre in self._centres(prior):
            result, sigma = self._settle(image, segs, line_alone, centre)
            if not result.fallback:
                break
        extra = {**prior.extra, "prior_pitch": centre.pitch, "prior_roll": centre.roll, "prior_sigma_deg": sigma}
        if result.fallback:
            return replace(prior, source="prior", extra=extra), result
        agreement = float(np.degrees(np.arccos(np.clip(result.up @ centre.up, -1.0, 1.0))))
        score = result.confidence * float(np.exp(-0.5 * (agreement / max(sigma, 5.0)) ** 2))
        turn = float(np.degrees(np.arccos(np.clip(result.up @ prior.up, -1.0, 1.0))))
        confidence, line_sigma = self.calibration(result.source, score)
        if self._far(agreement, sigma, score, turn):
            confidence = min(confidence, float(self.far_confidence))
        extra.update(score=score, line_confidence=result.confidence, prior_agreement_deg=agreement, prior_turn_deg=turn)
        estimate = Estimate.from_up(
            result.up,
            confidence=confidence,
            sigma_deg=line_sigma,
            source=result.source,
            generated=prior.generated,
            extra=extra,
        )
        return estimate, result


class GivenPrior(Method):
    """A fixed answer as a method: the prior of :func:`refine_with_prior` (and of a benchmark's noisy prior)."""

    name = "prior"

    def __init__(self, estimate: Estimate) -> None:
        self.prior = estimate

    def estimate(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        return [self.prior for _ in images]


def refine_with_prior(
    erp: np.ndarray | Tensor,
    prior_pitch: float,
    prior_roll: float,
    *,
    prior_sigma_deg: float = 10.0,
    prior_confidence: float = 1.0,
    max_radius_deg: float = 45.0,
    config: VPConfig | None = None,
    **options: Any,
) -> VPResult:
    """The functional form of :class:`HybridMethod`: one panorama, a given prior, the same code and defaults
    (those of ``upright/conf/method/hybrid.yaml``).

    The prior (pitch, roll in degrees, its expected error ``prior_sigma_deg`` and its confidence) is settled
    by the global line evidence as :meth:`HybridMethod.answer` does (:func:`upright.classical.choose_with_prior`
    within ``clip(3σ, 10°, max_radius_deg)``; the zenith rule when ``prior_confidence`` < 0.5). ``options``:
    the other :class:`HybridMethod` arguments (``zenith_rule_deg``, ``skyline``, ``far_confidence``, ...).

    Returns:
        the line choice the hybrid answered with (:class:`upright.classical.VPResult`: pitch, roll, up, the
        line evidence's ``confidence``, ``source``); when no candidate qualified, the prior exactly as given
        with ``fallback=True``, ``source="prior"`` and confidence 0.
    """
    prior = Estimate.from_angles(
        prior_pitch, prior_roll, confidence=float(prior_confidence), sigma_deg=float(prior_sigma_deg), source="prior"
    )
    hybrid = HybridMethod(GivenPrior(prior), vp=config, max_radius_deg=max_radius_deg, **options)
    _, result = hybrid.answer(erp, prior)
    assert result is not None  # a given prior always answers
    if result.fallback:  # the prior exactly as given
        result.pitch, result.roll = float(prior_pitch), float(prior_roll)
    return result
