"""Confidence calibration: a monotone map from a method's raw score to P(up error ≤ 5°) and a median error.

Each :class:`~upright.methods.base.Estimate` carries a raw score where higher means surer: for the network the
negative spread of its rotation ensemble (degrees), for a line answer the strength of its evidence times its
agreement with the prior. Scores of different sources are not comparable, so the calibration holds one curve
per source (``network``, ``manhattan``, ``horizon``, ``prior``). A curve is fitted by isotonic regression
(pool-adjacent-violators) of ``error ≤ 5°`` on the score over a labelled set — for the shipped model the
seeded tilts of the real dev panoramas (``upright benchmark real --fit-calibration``) — and summarised by
knots between which it is interpolated linearly; the median error per score bin gives ``sigma_deg``.

:func:`calibration_from_records` fits the curves of the shipped default from per-sample answers (what
``upright benchmark real --fit-calibration``, ``upright benchmark calibrate`` and ``upright reproduce-weights``
run).
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from upright.methods.registry import method_config

#: the error (degrees) whose probability the confidence is
CONFIDENCE_THRESHOLD_DEG = 5.0

#: the calibration curve of a refining network's unrefined answer (falls back to ``network`` where absent)
INITIAL_SOURCE = "network_initial"


def isotonic(values: Sequence[float], weights: Sequence[float] | None = None) -> np.ndarray:
    """Non-decreasing least-squares fit to ``values`` (in the given order): ``scipy.optimize.isotonic_regression``
    (pool adjacent violators)."""
    from scipy.optimize import isotonic_regression

    y = np.asarray(values, dtype=np.float64)
    if y.size == 0:
        return y
    w = None if weights is None else np.asarray(weights, dtype=np.float64)
    return isotonic_regression(y, weights=w, increasing=True).x


@dataclass
class Curve:
    """Knots (score, P(error ≤ 5°), median error) of one source, scores increasing."""

    scores: list[float]
    probability: list[float]
    median_error: list[float]
    samples: int = 0

    def __call__(self, score: float) -> tuple[float, float]:
        """(confidence, sigma_deg) at a raw score (clamped to the fitted range)."""
        if not self.scores:
            return 0.0, math.nan
        p = float(np.interp(score, self.scores, self.probability))
        sigma = float(np.interp(score, self.scores, self.median_error))
        return p, sigma


def fit_curve(scores: Sequence[float], errors: Sequence[float], bins: int = 6) -> Curve:
    """Isotonic P(error ≤ 5°) and a non-increasing median error against the score, at ``bins`` quantile knots."""
    order = np.argsort(np.asarray(scores, dtype=np.float64), kind="stable")
    s = np.asarray(scores, dtype=np.float64)[order]
    e = np.asarray(errors, dtype=np.float64)[order]
    if s.size == 0:
        return Curve([], [], [], 0)
    hit = isotonic((e <= CONFIDENCE_THRESHOLD_DEG).astype(np.float64))
    groups = [g for g in np.array_split(np.arange(s.size), min(bins, s.size)) if g.size]
    knots = [float(np.mean(s[g])) for g in groups]
    probability = [float(np.mean(hit[g])) for g in groups]
    medians = [float(np.median(e[g])) for g in groups]
    medians = list(-isotonic([-m for m in medians]))  # surer bins never have a larger median error
    return Curve(knots, probability, [float(m) for m in medians], int(s.size))


@dataclass
class Calibration:
    """One :class:`Curve` per source; ``uncalibrated`` sources fall back to :meth:`default`."""

    curves: dict[str, Curve] = field(default_factory=dict)
    description: str = ""

    def __call__(self, source: str, score: float) -> tuple[float, float]:
        """(confidence, sigma_deg) of a raw score of one source."""
        curve = self.curves.get(source)
        if curve is None or not curve.scores:
            return self.default(source, score)
        return curve(score)

    @staticmethod
    def default(source: str, score: float) -> tuple[float, float]:
        """An uncalibrated guess: a network's ensemble spread s (score −s) read as σ ≈ 2 + 1.5·s; a line answer's
        strength as its probability (σ 2°); a fallback inherits its prior's score."""
        if source in ("network", "prior") or source.startswith("network_"):
            sigma = 2.0 + 1.5 * max(-score, 0.0)
            return float(math.exp(-sigma / 6.0)), sigma
        return float(min(max(score, 0.0), 1.0)), 2.0

    def to_json(self) -> dict:
        return {
            "description": self.description,
            "threshold_deg": CONFIDENCE_THRESHOLD_DEG,
            "curves": {
                name: {
                    "scores": c.scores,
                    "probability": c.probability,
                    "median_error": c.median_error,
                    "samples": c.samples,
                }
                for name, c in self.curves.items()
            },
        }

    @classmethod
    def from_json(cls, data: Mapping) -> Calibration:
        curves = {
            name: Curve(list(c["scores"]), list(c["probability"]), list(c["median_error"]), int(c.get("samples", 0)))
            for name, c in dict(data.get("curves", {})).items()
        }
        return cls(curves, str(data.get("description", "")))

    @classmethod
    def load(cls, path: str | Path) -> Calibration:
        path = Path(path)
        try:
            return cls.from_json(json.loads(path.read_text()))
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise ValueError(f"{path}: not a calibration file ({error})") from error

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_json(), indent=2))
        return path


def network_row() -> str:
    """The ``network`` row with the default's switches (``network:e<ensemble>r<refine_steps>`` of the prior in
    ``upright/conf/method/hybrid.yaml``): the row whose answers the ``network`` curve is fitted on."""
    prior = method_config("hybrid")["prior"]
    return f"network:e{int(prior['ensemble'])}r{int(prior['refine_steps'])}"


def calibration_rows() -> tuple[str, str]:
    """The rows whose answers a calibration is fitted on: the default and :func:`network_row`."""
    return "default", network_row()


def calibration_from_records(records: list[dict[str, Any]], description: str) -> Calibration:
    """One curve per source from per-sample records (``upright benchmark real --per-sample``: ``row``,
    ``source``, ``score``, ``error_deg``, ``initial_score``, ``initial_error_deg``) of the default row and the network
    row with the default's switches (:func:`calibration_rows`); a refining network's unrefined answers get a curve
    of their own, ``network_initial`` (score: the negative spread of the first pass), since a refinement network's
    spread says something else. Declined answers and answers without a score are left out."""
    rows = calibration_rows()
    by_source: dict[str, tuple[list[float], list[float]]] = defaultdict(lambda: ([], []))
    for record in records:
        if record["row"] not in rows or record.get("pitch") is None or record.get("score") is None:
            continue
        scores, errs = by_source[record["source"]]
        scores.append(float(record["score"]))
        errs.append(float(record["error_deg"]))
        if record["row"] == rows[1] and record.get("initial_score") is not None:
            if record.get("initial_error_deg") is not None:
                scores, errs = by_source[INITIAL_SOURCE]
                scores.append(float(record["initial_score"]))
                errs.append(float(record["initial_error_deg"]))
    return Calibration({source: fit_curve(s, e) for source, (s, e) in by_source.items()}, description)
