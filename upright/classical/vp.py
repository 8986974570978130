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

:func:`refine_with_prior` (hybrid): the same RANSAC + least squares, restricted to directions within
``window_deg`` of a prior (e.g. a network's estimate); it falls back to the prior (``fallback=True``) when the
line evidence in the window is weak or the refined direction leaves the window.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import cv2
import numpy as np
import torch
from torch import Tensor

from upright.classical.lines import Segments, erp_gray, extract_segments
from upright.geometry import erp_directions, up_vector, up_vector_to_angles

__all__ = ["VPConfig", "VPResult", "estimate_up", "refine_with_prior", "vertical_evidence"]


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
    seed: int = 0


@dataclass
class VPResult:
    """An up-direction estimate.

    Attributes:
        pitch, roll: degrees, DESIGN.md §1 (``up == up_vector(pitch, roll)``).
        up: ``(3,)`` unit up vector R·ẑ in the tilted camera frame.
        confidence: in [0, 1]; higher is more trustworthy.
        inliers: number of segments supporting the vertical direction.
        segments: number of segments detected.
        support: inlier length of the vertical direction, radians of arc.
        fallback: True when :func:`refine_with_prior` returned the prior unchanged.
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
class _Candidate:
    """A candidate vertical direction with its evidence."""

    v: np.ndarray
    source: str  # "manhattan" or "horizon"
    support: float  # inlier length, radians
    count: int  # inlier segments
    quality: float  # spread of the inlier normals (manhattan) or covered fraction of the circle (horizon)
    score: float = 0.0


def _horizon(segs: Segments, config: VPConfig, rng: np.random.Generator) -> _Candidate | None:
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
    return _Candidate(h, "horizon", float(weights[mask].sum()), int(mask.sum()), float(bins.mean()))


def _choose_vertical(candidates: list[_Candidate], small: np.ndarray, config: VPConfig) -> tuple[_Candidate, float]:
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
) -> VPResult:
    v = v * (1.0 if v[2] >= 0 else -1.0)  # u_z = cos p cos r ≥ 0 for |p|, |r| ≤ 90°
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


def _segments(erp: np.ndarray | Tensor, config: VPConfig) -> tuple[np.ndarray, Segments]:
    gray = erp_gray(erp, config.height)
    segs = extract_segments(gray, face=config.face, min_length=config.min_length, detector=config.detector)
    return _small(gray), segs


def _confidence(candidate: _Candidate, margin: float, config: VPConfig) -> float:
    """support term × conditioning term × margin term, each in [0, 1]."""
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
        :class:`VPResult` with pitch, roll (degrees, DESIGN.md §1) or ``None`` (declined).
    """
    config = config or VPConfig()
    small, segs = _segments(erp, config)
    return _estimate_from_segments(small, segs, config)


def _estimate_from_segments(small: np.ndarray, segs: Segments, config: VPConfig) -> VPResult | None:
    if len(segs) < max(2, config.min_inliers):
        return None
    rng = np.random.default_rng(config.seed)
    sin_thr = math.sin(math.radians(config.inlier_deg))
    candidates: list[_Candidate] = []
    for axis in _manhattan_frame(segs.normals, segs.lengths, config, rng):
        v, mask, spread = _refine(segs.normals, segs.lengths, axis, sin_thr, config.refine_iterations)
        candidates.append(_Candidate(v, "manhattan", float(segs.lengths[mask].sum()), int(mask.sum()), spread))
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


def refine_with_prior(
    erp: np.ndarray | Tensor,
    prior_pitch: float,
    prior_roll: float,
    *,
    window_deg: float = 10.0,
    config: VPConfig | None = None,
) -> VPResult:
    """Hybrid estimate: refine a prior (e.g. a network's pitch, roll) with the line evidence near it.

    Only directions within `window_deg` of the prior up vector are hypothesised (pairs of segments whose great
    circles pass within the window), scored and refined by least squares. When the refined direction leaves
    the window or its evidence is too weak (same thresholds as :func:`estimate_up`, without the
    vertical-axis choice, which the prior settles), a horizon whose normal lies in the window is tried;
    failing both, the prior is returned with ``fallback=True``, ``source="prior"`` and confidence 0.

    Args:
        erp: the tilted panorama (see :func:`estimate_up`).
        prior_pitch, prior_roll: the prior, degrees.
        window_deg: search radius around the prior up vector, degrees.
        config: estimator settings.
    """
    config = config or VPConfig()
    _, segs = _segments(erp, config)
    return _refine_from_segments(segs, prior_pitch, prior_roll, window_deg, config)


def _fallback(prior_pitch: float, prior_roll: float, segments: int) -> VPResult:
    u = up_vector(float(prior_pitch), float(prior_roll)).double().numpy()
    return VPResult(
        pitch=float(prior_pitch),
        roll=float(prior_roll),
        up=u,
        confidence=0.0,
        inliers=0,
        segments=segments,
        fallback=True,
        source="prior",
    )


def _horizon_near(segs: Segments, u0: np.ndarray, cos_win: float, config: VPConfig) -> VPResult | None:
    """A horizon (one great circle of segments) whose normal lies within the window around u0, if any."""
    near = np.abs(segs.normals @ u0) > cos_win
    if not config.horizon or near.sum() < config.min_inliers:
        return None
    subset = Segments(segs.a[near], segs.b[near], segs.normals[near], segs.lengths[near], segs.face[near])
    found = _horizon(subset, config, np.random.default_rng(config.seed))
    if found is None or found.quality < config.min_horizon_coverage or abs(found.v @ u0) < cos_win:
        return None
    if found.count < config.min_inliers or found.support < config.min_support:
        return None
    confidence = _confidence(found, 1.0, config)
    if confidence < config.min_confidence:
        return None
    return _to_result(found.v, confidence, found.count, len(segs), found.support, source="horizon")


def _refine_from_segments(
    segs: Segments, prior_pitch: float, prior_roll: float, window_deg: float, config: VPConfig
) -> VPResult:
    u0 = up_vector(float(prior_pitch), float(prior_roll)).double().numpy()
    sin_thr = math.sin(math.radians(config.inlier_deg))
    cos_win = math.cos(math.radians(window_deg))
    # segments whose great circle passes within the window: |n·u0| < sin(window + threshold)
    near = np.abs(segs.normals @ u0) < math.sin(math.radians(min(window_deg + config.inlier_deg, 90.0)))
    if near.sum() >= config.min_inliers:
        normals, weights = segs.normals[near], segs.lengths[near]
        rng = np.random.default_rng(config.seed)
        hyps = _pair_hypotheses(normals, weights, config.hypotheses, rng)
        hyps = hyps * np.sign(hyps @ u0)[:, None]
        hyps = np.concatenate([hyps[hyps @ u0 >= cos_win], u0[None]])
        scores = _support(normals, weights, hyps, sin_thr)
        v = hyps[int(np.argmax(scores))]
        v, mask, spread = _refine(normals, weights, v, sin_thr, config.refine_iterations)
        support, count = float(weights[mask].sum()), int(mask.sum())
        strong = count >= config.min_inliers and support >= config.min_support and spread >= config.min_spread
        if strong and v @ u0 >= cos_win:
            confidence = _confidence(_Candidate(v, "manhattan", support, count, spread), 1.0, config)
            if confidence >= config.min_confidence:
                return _to_result(v, confidence, count, len(segs), support)
    horizon = _horizon_near(segs, u0, cos_win, config)
    return horizon if horizon is not None else _fallback(prior_pitch, prior_roll, len(segs))


def vertical_evidence(erp: np.ndarray | Tensor, *, config: VPConfig | None = None) -> Segments:
    """The lifted line segments the estimators use (for plots and debugging)."""
    config = config or VPConfig()
    return _segments(erp, config)[1]


def with_overrides(config: VPConfig | None = None, **changes: object) -> VPConfig:
    """A copy of `config` (default settings when None) with some fields changed."""
    return replace(config or VPConfig(), **changes)
