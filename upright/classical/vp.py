"""Vertical vanishing direction of a tilted panorama from straight lines (training-free baseline).

Pipeline (:func:`estimate_up`):

1. Grey ERP at ``config.height`` → cubemap (``config.face`` px) → LSD segments → great-circle normals n_i
   (:mod:`upright.classical.lines`), weighted by angular length w_i.
2. RANSAC over pairs: a hypothesis v = n_i × n_j (pairs drawn ∝ w); its support is the total length of the
   segments with angular residual |asin(n·v)| < ``inlier_deg``.
3. Manhattan frame: for each of the strongest distinct hypotheses v₁, the best pair of directions
   orthogonal to it (v₂ = n_k × v₁ from single segments, v₃ = v₁ × v₂); the frame with the largest total
   support wins. Every axis is then refined by weighted least squares on its inliers: the eigenvector of the
   smallest eigenvalue of Σ w n nᵀ (the direction most orthogonal to its lines' normals), iterated.
4. Horizon (``config.horizon``): the great circle holding the most segment length (sea, flat land) is a
   further candidate, its normal being the up direction, when its segments cover at least
   ``min_horizon_coverage`` of the circle (a single long line covers under half of it).
5. Which candidate is vertical: a horizontal Manhattan direction is itself a vanishing point, so every
   candidate (weak ones too) is scored by ``|v_z|`` (nearness to the camera's zenith/nadir; right whenever
   the total tilt is under 45°) plus ``brightness_weight`` × the luminance contrast between the two polar
   caps around it (sky and ceiling lights are brighter than ground and floor; horizontal axes show less
   contrast), which can resolve larger tilts. The sign is the one with v_z ≥ 0 (the up vector
   R·ẑ = (sin p cos r, −sin r, cos p cos r) has u_z ≥ 0 for |p|, |r| ≤ 90°).
6. (pitch, roll) = ``upright.geometry.up_vector_to_angles(v)``.

The estimate is declined (``None``) when the winning candidate's evidence is weak — fewer than
``min_inliers`` segments or ``min_support`` radians of inlier length, or inlier normals that do not constrain
v in two independent directions (spread under ``min_spread``; e.g. one sea horizon "supports" every
direction on it) — rather than answering with a better-supported horizontal direction; or when the
confidence is under ``min_confidence``. Confidence = support term (inlier length / ``support_ref``) ×
conditioning term (spread, or horizon coverage) × margin term (how clearly the winner beats the runner-up).
Thresholds were set on synthetic scenes and the real ``dev`` split only.

Known limit: beyond 45° of total tilt the vertical/horizontal choice rests on the brightness cue alone and
fails on scenes without a bright top (then usually with a ~90° error); inside ±30° (|p|, |r| ≤ 30) the
zenith rule is exact.

:func:`choose_with_prior` (the core of the hybrid, :class:`upright.methods.HybridMethod`, whose functional form is
:func:`upright.methods.refine_with_prior`): every candidate vertical of the global line evidence (Manhattan axes,
further vanishing directions, the horizon, the best direction near the prior), oriented and picked by a prior
(e.g. a network's estimate) within an acceptance radius set by the prior's expected error; it falls back to
the prior (``fallback=True``) only when no candidate near it has enough evidence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
import torch
from torch import Tensor

from upright.classical.lines import Segments, erp_gray, extract_segments
from upright.geometry import erp_directions, up_vector_to_angles

__all__ = [
    "Candidate",
    "VPConfig",
    "VPResult",
    "choose_with_prior",
    "estimate_from_segments",
    "estimate_up",
    "line_candidates",
    "prepare_segments",
    "vertical_evidence",
]


@dataclass(frozen=True)
class VPConfig:
    """Settings of the line-based up-direction estimator (angles in degrees, lengths in face pixels).

    Args:
        height: working ERP height; any input is resized to ``height×2·height``.
        face: cube face width, pixels.
        min_length: shortest line segment used, face pixels.
        detector: ``"auto"`` (LSD when OpenCV has it), ``"lsd"`` or ``"hough"`` (Canny + probabilistic Hough).
        hypotheses: RANSAC pair hypotheses drawn.
        inlier_deg: angular residual |asin(n·v)| under which a segment supports v.
        refine_iterations: least-squares re-weighting rounds on the inliers.
        frame_candidates: distinct strongest hypotheses tried as the first axis of a Manhattan frame.
        min_inliers: fewest inlier segments of the vertical direction for an answer.
        min_support: least inlier length (radians of arc) of the vertical direction for an answer.
        min_spread: least spread of the inlier normals (middle/largest eigenvalue of Σ w n nᵀ) for an answer.
        support_ref: inlier length (radians) at which the support term of the confidence saturates.
        brightness_weight: weight of the polar-cap luminance contrast when choosing the vertical axis.
        horizon: also hypothesise a horizon: one great circle holding many segments (sea, flat land), whose
            normal is the up direction.
        horizon_deg: angle between a segment's normal and the horizon's normal under which it lies on it.
        min_horizon_coverage: least fraction of the horizon circle covered by its segments for a candidate.
        min_confidence: answers under this confidence are declined (``None``).
        prior_min_inliers, prior_min_support, prior_min_spread, prior_min_horizon_coverage: the lower bars of
            the hybrid (:func:`choose_with_prior`): a candidate that a prior already points at needs less
            evidence than one chosen from scratch.
        prior_weak_strength, prior_weak_sigmas: in the hybrid, a candidate weaker than ``prior_weak_strength``
            (line strength and frame support both under it) answers only within ``prior_weak_sigmas``·σ of the
            prior (σ: the prior's expected error): weak evidence may refine a prior within the prior's own
            uncertainty, not overrule it (``inf``: any candidate inside the acceptance radius may answer).
        seed: RNG seed of the RANSAC draws (the estimate is deterministic).
    """

    height: int = 512
    face: int = 256
    min_length: float = 15.0
    detector: str = "auto"
    hypotheses: int = 1000
    inlier_deg: float = 1.5
    refine_iterations: int = 3
    frame_candidates: int = 4
    min_inliers: int = 10
    min_support: float = 2.0
    min_spread: float = 0.1
    support_ref: float = 6.0
    brightness_weight: float = 1.0
    horizon: bool = True
    horizon_deg: float = 1.0
    min_horizon_coverage: float = 0.5
    min_confidence: float = 0.3
    prior_min_inliers: int = 5
    prior_min_support: float = 1.0
    prior_min_spread: float = 0.05
    prior_min_horizon_coverage: float = 0.3
    prior_weak_strength: float = 0.5
    prior_weak_sigmas: float = 2.0
    seed: int = 0


@dataclass
class VPResult:
    """An up-direction estimate.

    Attributes:
        pitch, roll: degrees, docs/conventions.md §1 (``up == up_vector(pitch, roll)``).
        up: ``(3,)`` unit up vector R·ẑ in the tilted camera frame.
        confidence: in [0, 1]; higher is more trustworthy.
        inliers: number of segments supporting the vertical direction.
        segments: number of segments detected.
        support: inlier length of the vertical direction, radians of arc.
        fallback: True when the hybrid (:func:`choose_with_prior`) kept the prior unchanged.
        axes: ``k×3`` the chosen vertical (row 0) and the other Manhattan axes found.
        source: the evidence of the answer: ``"manhattan"`` (vertical lines), ``"horizon"`` (one great circle
            holding many segments) or ``"prior"`` (hybrid fallback).
    """

    pitch: float
    roll: float
    up: np.ndarray
    confidence: float
    inliers: int
    segments: int
    support: float = 0.0
    fallback: bool = False
    axes: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    source: str = "manhattan"

    @property
    def angles(self) -> tuple[float, float]:
        """(pitch, roll) in degrees."""
        return self.pitch, self.roll


# ----------------------------------------------------------------------------------------------------------
# RANSAC and least squares on great-circle normals
# ----------------------------------------------------------------------------------------------------------
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _pair_hypotheses(normals: np.ndarray, weights: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``K×3`` unit directions n_i × n_j of length-weighted random pairs (near-parallel pairs dropped)."""
    if normals.shape[0] < 2:
        return np.zeros((0, 3))
    p = weights / weights.sum()
    i = rng.choice(normals.shape[0], count, p=p)
    j = rng.choice(normals.shape[0], count, p=p)
    v = np.cross(normals[i], normals[j])
    norm = np.linalg.norm(v, axis=-1)
    keep = norm > math.sin(math.radians(2.0))  # the same great circle twice fixes no direction
    return v[keep] / norm[keep, None]


def _support(normals: np.ndarray, weights: np.ndarray, dirs: np.ndarray, sin_thr: float) -> np.ndarray:
    """Total weight of the segments with |n·v| < sin_thr, for every direction ``K×3`` → ``K``."""
    if dirs.shape[0] == 0 or normals.shape[0] == 0:
        return np.zeros(dirs.shape[0])
    return (np.abs(dirs @ normals.T) < sin_thr).astype(np.float64) @ weights


def _refine(
    normals: np.ndarray, weights: np.ndarray, v: np.ndarray, sin_thr: float, iterations: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """Least-squares direction most orthogonal to its inliers' normals; (v, inlier mask, spread)."""
    spread = 0.0
    inliers = np.abs(normals @ v) < sin_thr
    for _ in range(max(1, iterations)):
        if inliers.sum() < 2:
            break
        n, w = normals[inliers], weights[inliers]
        scatter = (n * w[:, None]).T @ n  # Σ w n nᵀ
        values, vectors = np.linalg.eigh(scatter)  # ascending
        new = vectors[:, 0] * (1.0 if vectors[:, 0] @ v >= 0 else -1.0)
        spread = float(values[1] / max(values[2], 1e-12))
        v = new
        inliers = np.abs(normals @ v) < sin_thr
    return v, inliers, spread


# ----------------------------------------------------------------------------------------------------------
# Manhattan frame and the choice of the vertical axis
# ----------------------------------------------------------------------------------------------------------
def _manhattan_frame(
    normals: np.ndarray, weights: np.ndarray, config: VPConfig, rng: np.random.Generator
) -> list[np.ndarray]:
    """Up to three mutually orthogonal directions with the most total line support (strongest first)."""
    sin_thr = math.sin(math.radians(config.inlier_deg))
    hyps = _pair_hypotheses(normals, weights, config.hypotheses, rng)
    if hyps.shape[0] == 0:
        return []
    scores = _support(normals, weights, hyps, sin_thr)
    # Single-segment directions on the great circle ⟂ v₁: v₂ = n_k × v₁.
    best_total, best_frame = -1.0, []
    tried: list[np.ndarray] = []
    for k in np.argsort(-scores):
        v1 = hyps[k]
        if any(abs(v1 @ t) > math.cos(math.radians(5.0)) for t in tried):
            continue
        tried.append(v1)
        v2 = np.cross(normals, v1)
        norm = np.linalg.norm(v2, axis=-1)
        keep = norm > 0.2
        frame = [v1]
        total = scores[k]
        if keep.any():
            v2 = v2[keep] / norm[keep, None]
            v3 = np.cross(v1, v2)
            s2 = _support(normals, weights, v2, sin_thr)
            s3 = _support(normals, weights, v3, sin_thr)
            m = int(np.argmax(s2 + s3))
            frame, total = [v1, v2[m], v3[m]], total + s2[m] + s3[m]
        if total > best_total:
            best_total, best_frame = total, frame
        if len(tried) >= config.frame_candidates:
            break
    return best_frame


def _cap_contrast(small: np.ndarray, axis: np.ndarray, cos_cap: float = 0.7) -> float:
    """Mean luminance within the polar cap around +axis minus that around −axis (solid-angle weighted).

    `small` is a coarse grey ERP (see :func:`_small`): a mean needs no detail.
    """
    h, w = small.shape
    dirs = erp_directions(h, w, dtype=torch.float64).numpy()
    area = np.sqrt(np.clip(1.0 - dirs[..., 2] ** 2, 0.0, 1.0))
    dots = dirs @ axis
    plus, minus = dots > cos_cap, dots < -cos_cap
    if not plus.any() or not minus.any():
        return 0.0
    return float(np.average(small[plus], weights=area[plus]) - np.average(small[minus], weights=area[minus]))


def _small(gray: np.ndarray, height: int = 64) -> np.ndarray:
    return cv2.resize(gray, (2 * height, height), interpolation=cv2.INTER_AREA)


@dataclass
class Candidate:
    """A candidate vertical direction with its evidence."""

    v: np.ndarray
    source: str  # "manhattan" or "horizon"
    support: float  # inlier length, radians
    count: int  # inlier segments
    quality: float  # spread of the inlier normals (manhattan) or covered fraction of the circle (horizon)
    score: float = 0.0


def _horizon(segs: Segments, config: VPConfig, rng: np.random.Generator) -> Candidate | None:
    """The great circle holding the most segment length, as a candidate up direction (its normal)."""
    normals, weights = segs.normals, segs.lengths
    cos_thr = math.cos(math.radians(config.horizon_deg))
    picks = rng.choice(normals.shape[0], min(300, normals.shape[0]), p=weights / weights.sum(), replace=False)
    hyps = normals[picks]
    scores = (np.abs(hyps @ normals.T) > cos_thr).astype(np.float64) @ weights
    h = hyps[int(np.argmax(scores))]
    for _ in range(3):
        dots = normals @ h
        mask = np.abs(dots) > cos_thr
        h = _unit((normals[mask] * (np.sign(dots[mask]) * weights[mask])[:, None]).sum(0))
    mask = np.abs(normals @ h) > cos_thr
    if mask.sum() < 2:
        return None
    # fraction of the circle covered by the inlier segments, in 5° bins of azimuth around h
    e1 = _unit(np.cross(h, [1.0, 0.0, 0.0] if abs(h[0]) < 0.9 else [0.0, 1.0, 0.0]))
    e2 = np.cross(h, e1)
    phi_a = np.arctan2(segs.a[mask] @ e2, segs.a[mask] @ e1)
    phi_b = np.arctan2(segs.b[mask] @ e2, segs.b[mask] @ e1)
    delta = np.angle(np.exp(1j * (phi_b - phi_a)))
    bins = np.zeros(72, bool)
    for start, d in zip(phi_a, delta, strict=True):
        t = start + np.linspace(0.0, 1.0, max(2, int(abs(d) / math.radians(2.5)) + 2)) * d
        bins[((t + math.pi) / (2 * math.pi) * 72).astype(int) % 72] = True
    return Candidate(h, "horizon", float(weights[mask].sum()), int(mask.sum()), float(bins.mean()))


def _choose_vertical(candidates: list[Candidate], small: np.ndarray, config: VPConfig) -> tuple[Candidate, float]:
    """The vertical among valid candidates and the margin of its score over the runner-up.

    Score: |v_z| (nearness to the camera's zenith/nadir) + ``brightness_weight`` × |polar-cap contrast|.
    Candidates within 5° of a better-scored one are merged (not counted as a runner-up).
    """
    for c in candidates:
        c.score = abs(float(c.v[2])) + config.brightness_weight * abs(_cap_contrast(small, c.v))
    ranked = sorted(candidates, key=lambda c: c.score, reverse=True)
    best = ranked[0]
    rivals = [c for c in ranked[1:] if abs(float(c.v @ best.v)) < math.cos(math.radians(5.0))]
    margin = best.score - rivals[0].score if rivals else 1.0
    return best, margin


def _to_result(
    v: np.ndarray,
    confidence: float,
    inliers: int,
    segments: int,
    support: float,
    *,
    fallback: bool = False,
    axes: np.ndarray | None = None,
    source: str = "manhattan",
    orient: np.ndarray | None = None,
) -> VPResult:
    # Without a prior: u_z = cos p cos r ≥ 0 for |p|, |r| ≤ 90°; with one, the sign closer to it (near ±90°
    # of tilt the z sign is no guide).
    reference = orient if orient is not None else np.array([0.0, 0.0, 1.0])
    v = v * (1.0 if v @ reference >= 0 else -1.0)
    pitch, roll = up_vector_to_angles(torch.as_tensor(v, dtype=torch.float64)).tolist()
    return VPResult(
        pitch=float(pitch),
        roll=float(roll),
        up=v.astype(np.float64),
        confidence=float(np.clip(confidence, 0.0, 1.0)),
        inliers=int(inliers),
        segments=int(segments),
        support=float(support),
        fallback=fallback,
        axes=np.zeros((0, 3)) if axes is None else axes,
        source=source,
    )


def prepare_segments(erp: np.ndarray | Tensor, config: VPConfig) -> tuple[np.ndarray, Segments]:
    """(the small grey image the brightness cue reads, the line segments) of a panorama: what
    :func:`estimate_from_segments` and :func:`choose_with_prior` take, extracted once per image."""
    gray = erp_gray(erp, config.height)
    segs = extract_segments(gray, face=config.face, min_length=config.min_length, detector=config.detector)
    return _small(gray), segs


def _confidence(candidate: Candidate, margin: float, config: VPConfig) -> float:
    """support term × conditioning term × margin term, each in [0, 1] (a skyline: its own strength)."""
    if candidate.source == "skyline":
        return float(candidate.quality)
    support = min(1.0, candidate.support / config.support_ref)
    if candidate.source == "horizon":
        quality = min(1.0, candidate.quality)
    else:
        quality = min(1.0, candidate.quality / (3 * config.min_spread))
    return support * quality * min(1.0, 0.5 + 5.0 * max(margin, 0.0))


def estimate_up(erp: np.ndarray | Tensor, *, config: VPConfig | None = None) -> VPResult | None:
    """Up direction of a tilted ERP panorama from its straight lines, or ``None`` when the evidence is weak.

    Args:
        erp: one panorama, numpy ``H×2H×3`` (uint8 or float in [0, 1]) or torch ``3×H×W`` / ``1×3×H×W``; any
            height (resized to ``config.height``).
        config: estimator settings (:class:`VPConfig`).

    Returns:
        :class:`VPResult` with pitch, roll (degrees, docs/conventions.md §1) or ``None`` (declined).
    """
    config = config or VPConfig()
    small, segs = prepare_segments(erp, config)
    return estimate_from_segments(small, segs, config)


def estimate_from_segments(small: np.ndarray, segs: Segments, config: VPConfig) -> VPResult | None:
    """:func:`estimate_up` on segments already extracted (:func:`prepare_segments`)."""
    if len(segs) < max(2, config.min_inliers):
        return None
    rng = np.random.default_rng(config.seed)
    sin_thr = math.sin(math.radians(config.inlier_deg))
    candidates: list[Candidate] = []
    for axis in _manhattan_frame(segs.normals, segs.lengths, config, rng):
        v, mask, spread = _refine(segs.normals, segs.lengths, axis, sin_thr, config.refine_iterations)
        candidates.append(Candidate(v, "manhattan", float(segs.lengths[mask].sum()), int(mask.sum()), spread))
    if config.horizon:
        horizon = _horizon(segs, config, rng)
        if horizon is not None and horizon.quality >= config.min_horizon_coverage:
            candidates.append(horizon)
    if not candidates:
        return None
    axes = [c.v for c in candidates if c.source == "manhattan"]
    # Every axis competes (a weak one too): when the most vertical-looking direction has too little evidence
    # the answer is declined rather than replaced by a well-supported horizontal direction.
    best, margin = _choose_vertical(candidates, small, config)
    if best.count < config.min_inliers or best.support < config.min_support:
        return None
    if best.source == "manhattan" and best.quality < config.min_spread:
        return None  # its inliers (nearly) share one great circle: they constrain nothing
    confidence = _confidence(best, margin, config)
    if confidence < config.min_confidence:
        return None
    others = [a for a in axes if abs(float(a @ best.v)) < math.cos(math.radians(5.0))]
    return _to_result(
        best.v, confidence, best.count, len(segs), best.support, axes=np.stack([best.v, *others]), source=best.source
    )


def _fallback(u0: np.ndarray, segments: int) -> VPResult:
    pitch, roll = up_vector_to_angles(torch.as_tensor(u0, dtype=torch.float64)).tolist()
    return VPResult(
        pitch=float(pitch),
        roll=float(roll),
        up=u0.astype(np.float64),
        confidence=0.0,
        inliers=0,
        segments=segments,
        fallback=True,
        source="prior",
    )


def _vanishing_directions(segs: Segments, config: VPConfig, rng: np.random.Generator, count: int) -> list[Candidate]:
    """Up to ``count`` distinct vanishing directions by sequential RANSAC: find the best-supported direction,
    refine it by least squares, remove its inliers, repeat."""
    sin_thr = math.sin(math.radians(config.inlier_deg))
    remaining = np.ones(len(segs), bool)
    found: list[Candidate] = []
    for _ in range(count):
        idx = np.flatnonzero(remaining)
        if idx.size < max(2, config.min_inliers):
            break
        hyps = _pair_hypotheses(segs.normals[idx], segs.lengths[idx], config.hypotheses, rng)
        if hyps.shape[0] == 0:
            break
        v = hyps[int(np.argmax(_support(segs.normals[idx], segs.lengths[idx], hyps, sin_thr)))]
        v, mask, spread = _refine(segs.normals, segs.lengths, v, sin_thr, config.refine_iterations)
        if not (mask & remaining).any():
            break
        found.append(Candidate(v, "manhattan", float(segs.lengths[mask].sum()), int(mask.sum()), spread))
        remaining &= ~mask
    return found


def _near_prior(segs: Segments, u0: np.ndarray, radius_deg: float, config: VPConfig) -> Candidate | None:
    """The best-supported direction within ``radius_deg`` of u0 (pairs of segments whose great circles pass
    near it), refined by least squares: the vertical when its lines are too few to win globally."""
    sin_thr = math.sin(math.radians(config.inlier_deg))
    near = np.abs(segs.normals @ u0) < math.sin(math.radians(min(radius_deg + config.inlier_deg, 90.0)))
    if near.sum() < max(2, config.min_inliers):
        return None
    normals, weights = segs.normals[near], segs.lengths[near]
    hyps = _pair_hypotheses(normals, weights, config.hypotheses, np.random.default_rng(config.seed))
    hyps = hyps * np.where(hyps @ u0 >= 0, 1.0, -1.0)[:, None]
    hyps = np.concatenate([hyps[hyps @ u0 >= math.cos(math.radians(radius_deg))], u0[None]])
    v = hyps[int(np.argmax(_support(normals, weights, hyps, sin_thr)))]
    v, mask, spread = _refine(segs.normals, segs.lengths, v, sin_thr, config.refine_iterations)
    return Candidate(v, "manhattan", float(segs.lengths[mask].sum()), int(mask.sum()), spread)


def _horizon_near(segs: Segments, u0: np.ndarray, radius_deg: float, config: VPConfig) -> Candidate | None:
    """The horizon among the segments that could lie on a great circle whose normal is within ``radius_deg``
    of u0 (a faint horizon that a stronger, unrelated circle would hide globally)."""
    near = np.abs(segs.normals @ u0) > math.cos(math.radians(radius_deg + config.horizon_deg))
    if not config.horizon or near.sum() < 2:
        return None
    subset = Segments(segs.a[near], segs.b[near], segs.normals[near], segs.lengths[near], segs.face[near])
    return _horizon(subset, config, np.random.default_rng(config.seed))


def line_candidates(
    segs: Segments, config: VPConfig, *, prior: np.ndarray | None = None, radius_deg: float = 45.0
) -> list[Candidate]:
    """Every candidate vertical direction of the global line evidence, distinct within 3°: the Manhattan
    frame's axes, further vanishing directions (sequential RANSAC), the horizon's normal (one great circle
    holding many segments) and, with a ``prior``, the best-supported direction within ``radius_deg`` of it."""
    rng = np.random.default_rng(config.seed)
    sin_thr = math.sin(math.radians(config.inlier_deg))
    pool: list[Candidate] = []
    if len(segs) >= max(2, config.min_inliers):
        for axis in _manhattan_frame(segs.normals, segs.lengths, config, rng):
            v, mask, spread = _refine(segs.normals, segs.lengths, axis, sin_thr, config.refine_iterations)
            pool.append(Candidate(v, "manhattan", float(segs.lengths[mask].sum()), int(mask.sum()), spread))
        pool.extend(_vanishing_directions(segs, config, rng, count=6))
        if config.horizon:
            horizon = _horizon(segs, config, rng)
            if horizon is not None:
                pool.append(horizon)
        if prior is not None:
            near = _near_prior(segs, prior, radius_deg, config)
            if near is not None:
                pool.append(near)
            horizon = _horizon_near(segs, prior, radius_deg, config)
            if horizon is not None:
                pool.append(horizon)
    distinct: list[Candidate] = []
    for c in sorted(pool, key=lambda c: c.support, reverse=True):
        if all(abs(float(c.v @ d.v)) < math.cos(math.radians(3.0)) for d in distinct):
            distinct.append(c)
    return distinct


def _qualifies(c: Candidate, config: VPConfig) -> bool:
    """Enough evidence for a hybrid answer (the ``prior_min_*`` thresholds)."""
    if c.count < config.prior_min_inliers or c.support < config.prior_min_support:
        return False
    if c.source == "horizon":
        return c.quality >= config.prior_min_horizon_coverage
    if c.source == "skyline":
        return c.quality >= 0.3
    return c.quality >= config.prior_min_spread


def _frame_support(
    v: np.ndarray, candidates: list[Candidate], strengths: list[float], sin_orthogonal: float
) -> tuple[float, tuple[np.ndarray, np.ndarray] | None]:
    """How well ``v`` completes a Manhattan frame: the weaker strength of the best pair of mutually orthogonal
    candidates both orthogonal to it (and that pair), else half the strength of the best single one."""
    orthogonal = [
        (d.v, s) for d, s in zip(candidates, strengths, strict=True) if s > 0 and abs(float(d.v @ v)) < sin_orthogonal
    ]
    single = 0.5 * max((s for _, s in orthogonal), default=0.0)
    best, pair = single, None
    for i, (a, sa) in enumerate(orthogonal):
        for b, sb in orthogonal[i + 1 :]:
            if abs(float(a @ b)) < sin_orthogonal and min(sa, sb) > best:
                best, pair = min(sa, sb), (a, b)
    return min(best, 1.0), pair


def choose_with_prior(
    segs: Segments,
    u0: np.ndarray,
    prior_sigma_deg: float,
    max_radius_deg: float,
    config: VPConfig,
    extra: list[Candidate] | None = None,
) -> VPResult:
    """The hybrid's choice (:class:`upright.methods.HybridMethod`): the vertical direction of the GLOBAL line
    evidence (already extracted segments) that the prior ``u0`` (a unit up vector, e.g. a network's) picks out.

    Every candidate vertical over the whole panorama (:func:`line_candidates`: Manhattan axes, further
    vanishing directions, the horizon's normal, and the best direction near the prior) is oriented by the
    prior (the sign closer to it, never by the sign of its z component) and may answer when it lies within
    the acceptance radius ``clip(3·prior_sigma_deg, 10°, max_radius_deg)`` of the prior: the wrong Manhattan
    axes lie 90° from the vertical, so a prior within ~45° tells them apart, and a sure prior (small σ)
    narrows the radius so that weak, stray directions cannot pull it away. Among the candidates with enough
    evidence (the ``prior_min_*`` thresholds of :class:`VPConfig`) the one with the largest
    ``(strength + frame) × exp(−θ²/2s²)`` wins (θ its angle to the prior, s = 1.5·max(σ, 5°), ``frame`` the
    strength of the pair of orthogonal candidates orthogonal to it, or half that of a single one: a vertical
    has two horizontal Manhattan axes, a stray direction of a few clutter lines at most one), polished by the
    frame's cross product. An axis of a strong, complete Manhattan frame may answer anywhere within
    ``max_radius_deg`` (its other axes are 90° away), so that a network that is wrong but sure is corrected.
    Only when no candidate qualifies is the prior returned, with ``fallback=True``, ``source="prior"`` and
    confidence 0.
    ``extra``: further candidates (e.g. the sky/ground boundary of :mod:`upright.classical.skyline`).
    """
    u0 = _unit(np.asarray(u0, dtype=np.float64))
    sigma = max(float(prior_sigma_deg), 0.5)
    radius = float(np.clip(3.0 * sigma, 10.0, max_radius_deg))
    spread_deg = 1.5 * max(sigma, 5.0)
    best, best_score = None, 0.0
    candidates = line_candidates(segs, config, prior=u0, radius_deg=radius) + list(extra or [])
    strengths = [_confidence(c, 1.0, config) if _qualifies(c, config) else 0.0 for c in candidates]
    sin_orthogonal = math.sin(math.radians(3.0))
    for c, strength in zip(candidates, strengths, strict=True):
        v = c.v if float(c.v @ u0) >= 0 else -c.v  # orient by the prior
        theta = math.degrees(math.acos(min(1.0, float(v @ u0))))
        if theta > max_radius_deg or strength <= 0.0:
            continue
        # A true vertical is orthogonal to two orthogonal horizontal Manhattan axes; a stray direction of a few
        # clutter lines is at most orthogonal to one.
        frame, pair = _frame_support(c.v, candidates, strengths, sin_orthogonal)
        # An axis of a strong, complete Manhattan frame may answer up to max_radius_deg from a (wrongly) sure
        # prior: its other axes lie 90° away, so within 45° of the prior it can only be the vertical.
        strong_frame = strength >= 0.5 and pair is not None and frame >= 0.5
        if theta > radius and not strong_frame:
            continue
        weak = strength < config.prior_weak_strength and frame < config.prior_weak_strength
        if weak and theta > config.prior_weak_sigmas * sigma:
            continue
        score = (strength + frame) * math.exp(-0.5 * (theta / spread_deg) ** 2)
        if score > best_score:
            if pair is not None and frame >= 0.5:  # polish with the frame: v ⟂ both horizontal axes
                cross = _unit(np.cross(pair[0], pair[1]))
                cross = cross if float(cross @ v) >= 0 else -cross
                v = _unit(strength * v + frame * cross)
            best, best_score = Candidate(v, c.source, c.support, c.count, c.quality), score
    if best is None:
        return _fallback(u0, len(segs))
    confidence = _confidence(best, 1.0, config)
    return _to_result(best.v, confidence, best.count, len(segs), best.support, source=best.source, orient=u0)


def vertical_evidence(erp: np.ndarray | Tensor, *, config: VPConfig | None = None) -> Segments:
    """The lifted line segments the estimators use (for plots and debugging)."""
    config = config or VPConfig()
    return prepare_segments(erp, config)[1]


def with_overrides(config: VPConfig | None = None, **changes: object) -> VPConfig:
    """A copy of `config` (default settings when None) with some fields changed."""
    return replace(config or VPConfig(), **changes)
