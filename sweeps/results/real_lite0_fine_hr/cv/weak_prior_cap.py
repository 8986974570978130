"""Probe (negative): cap a weak line answer's confidence at its prior's, read leave-one-fold-out.

    python sweeps/results/real_lite0_fine_hr/cv/weak_prior_cap.py

The default's line answers (``manhattan``, ``horizon``) scoring under a threshold get min(their confidence, the
prior's confidence), both from curves fitted on the other folds (the prior is the ``network:e8r1`` row of the
same sample: the hybrid's prior has exactly those switches). Does it remove the answers more than 12° off at
confidence ≥ 0.7, and what does it do to the Brier score?
"""

import json
import sys
from pathlib import Path

import numpy as np

from upright.methods.calibration import calibration_from_records

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "real_lite0" / "recal"))
from recalibrate import rated  # noqa: E402

records = [json.loads(line) for line in open(HERE / "three_folds.jsonl")]
rows = []
for k in (0, 1, 2):
    curves = calibration_from_records([r for r in records if r["fold"] != k], f"folds other than {k}")
    prior = {(r["name"], r["range"]): r for r in records if r["fold"] == k and r["row"] == "network:e8r1"}
    mine = [r for r in records if r["fold"] == k and r["row"] == "default"]
    for r, confidence in zip(mine, rated(mine, curves), strict=True):
        prior_confidence = curves("network", prior[(r["name"], r["range"])]["score"])[0]
        line_score = r["score"] if r["source"] != "prior" else np.nan
        rows.append((r["error_deg"], float(confidence), prior_confidence, line_score, r["range"]))
errors, confidence, prior_confidence, score, ranges = (np.array(c, dtype=float) for c in zip(*rows, strict=True))
hits = errors <= 5


def report(name: str, c: np.ndarray) -> None:
    gross = {k: int(((errors > 12) & (c >= 0.7) & (ranges == k)).sum()) for k in (30, 60)}
    print(f"{name:44s} Brier {np.mean((c - hits) ** 2):.4f}, >12° at ≥0.7 {gross}, mean confidence {c.mean():.3f}")


report("refitted curves, as they ship", confidence)
for threshold in (0.1, 0.15, 0.2, 0.3):
    weak = np.isfinite(score) & (score < threshold)
    capped = confidence.copy()
    capped[weak] = np.minimum(confidence[weak], prior_confidence[weak])
    report(f"score < {threshold}: at most the prior's (n={weak.sum()})", capped)
weak = np.isfinite(score) & (score < 0.15)
print(f"line answers scoring < 0.15: {weak.sum()}, within 5° on {hits[weak].mean():.3f}, mean confidence "
      f"{confidence[weak].mean():.3f}, their priors' {prior_confidence[weak].mean():.3f}")  # fmt: skip
