"""Fit the ``--ensemble 1`` confidence curves (two-view score) and measure how much they mean.

    upright benchmark real --root '../shared/data/real_panoramas_train*' --split all --seeds 1 \\
        --rows network:e1r1 --per-sample trainable_e1.jsonl --json trainable_e1.json
    python sweeps/results/two_view/fit.py trainable_e1.jsonl [--write upright/weights/real_lite0.calibration.json]

Out of fold (what the shipped curves are fitted on since 2026-12-20): the same row on each fold's held-out
panoramas, answered by the network trained without them (``sweeps/results/real_lite0/eval_fold.sh K oof`` with
``ROWS=network:e1r1 TAG=_e1``), pooled::

    python sweeps/results/two_view/fit.py oof_fold0_e1.jsonl oof_fold1_e1.jsonl oof_fold2_e1.jsonl \
        --against upright/weights/real_lite0.calibration.json [--write upright/weights/real_lite0.calibration.json]

Curves (:func:`upright.methods.calibration.fit_curve`): ``network_two_view`` from the ``network:e1r1`` answers
(the refiner's two views), ``network_two_view_initial`` from their first pass (``initial_score``,
``initial_error_deg``: the answer without refinement). Quality, per curve: AUROC of the score for "error ≤ 5°",
the Brier score of the fitted confidence against the constant confidence every image used to get, and the
reliability (confidence bins vs acc@5) of curves fitted on half of the panoramas and read on the other half
(2-fold by panorama name, both ways), so the fit itself is scored out of sample. ``--write`` adds the two
curves (fitted on all answers) to a calibration file, keeping its other curves.
"""

from __future__ import annotations

import argparse
import json
import zlib
from pathlib import Path

import numpy as np

from upright.methods.calibration import Calibration, fit_curve

OLD_CONSTANT = 0.897  # what every --ensemble 1 image got before (the uncalibrated default at score 0)


def auroc(scores: np.ndarray, hits: np.ndarray) -> float:
    """P(score of a hit > score of a miss), ties counted half (Mann–Whitney)."""
    pos, neg = scores[hits], scores[~hits]
    if not pos.size or not neg.size:
        return float("nan")
    greater = (pos[:, None] > neg[None, :]).mean()
    ties = (pos[:, None] == neg[None, :]).mean()
    return float(greater + 0.5 * ties)


def quality(names: list[str], scores: np.ndarray, errors: np.ndarray) -> dict:
    hits = errors <= 5.0
    fold = np.array([zlib.crc32(n.encode()) % 2 for n in names])
    confidence = np.empty_like(scores)
    for k in (0, 1):  # fitted on the other half of the panoramas
        curve = fit_curve(scores[fold != k], errors[fold != k])
        confidence[fold == k] = [curve(s)[0] for s in scores[fold == k]]
    bins = []
    for low, high in ((0.0, 0.5), (0.5, 0.7), (0.7, 0.8), (0.8, 0.9), (0.9, 1.01)):
        inside = (confidence >= low) & (confidence < high)
        if inside.any():
            bins.append({"confidence": f"[{low:.1f}, {min(high, 1.0):.1f}]", "n": int(inside.sum()),
                         "mean_confidence": round(float(confidence[inside].mean()), 3),
                         "acc@5": round(float(hits[inside].mean()), 3)})  # fmt: skip
    return {
        "samples": int(scores.size),
        "acc@5": round(float(hits.mean()), 4),
        "auroc": round(auroc(scores, hits), 4),
        "brier_cross_fitted": round(float(np.mean((confidence - hits) ** 2)), 4),
        "brier_old_constant": round(float(np.mean((OLD_CONSTANT - hits) ** 2)), 4),
        "brier_base_rate": round(float(np.mean((hits.mean() - hits) ** 2)), 4),
        "reliability_cross_fitted": bins,
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("per_sample", type=Path, nargs="+", help="per-sample files, pooled (e.g. one per fold)")
    parser.add_argument("--write", type=Path, default=None)
    parser.add_argument("--against", type=Path, default=None, help="also score this file's curves on the answers")
    args = parser.parse_args()
    records = [json.loads(line) for path in args.per_sample for line in path.read_text().splitlines() if line.strip()]
    final = [r for r in records if r["row"] == "network:e1r1" and r.get("score") is not None]
    plain = [r for r in records if r["row"] == "network:e1r0" and r.get("score") is not None]
    sets = {
        "network_two_view": ([r["name"] for r in final], [r["score"] for r in final], [r["error_deg"] for r in final]),
        "network_two_view_initial": (
            [r["name"] for r in final],
            [r["initial_score"] for r in final],
            [r["initial_error_deg"] for r in final],
        ),
        "e1r0 (check: read with the initial curve)": (
            [r["name"] for r in plain],
            [r["score"] for r in plain],
            [r["error_deg"] for r in plain],
        ),
    }
    report = {
        name: quality(n, np.asarray(s, float), np.asarray(e, float)) for name, (n, s, e) in sets.items() if len(s)
    }
    if args.against:  # curves fitted elsewhere (e.g. in sample), read on these answers as they are
        given = Calibration.load(args.against)
        for name in ("network_two_view", "network_two_view_initial"):
            if name in given.curves and name in report:
                _, s, e = sets[name]
                hits = np.asarray(e, float) <= 5.0
                confidence = np.array([given.curves[name](x)[0] for x in s])
                report[name][f"brier_of_{args.against.name}"] = round(float(np.mean((confidence - hits) ** 2)), 4)
                report[name][f"mean_confidence_of_{args.against.name}"] = round(float(confidence.mean()), 4)
    print(json.dumps(report, indent=2))
    if args.write:
        calibration = Calibration.load(args.write)
        for name in ("network_two_view", "network_two_view_initial"):
            _, s, e = sets[name]
            calibration.curves[name] = fit_curve(s, e)
        calibration.save(args.write)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
