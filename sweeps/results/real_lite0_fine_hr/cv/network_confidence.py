"""The network's own confidence (``network:e8r1`` rows) before and after the refit, read leave-one-fold-out.

python sweeps/results/real_lite0_fine_hr/cv/network_confidence.py
"""

import json
from pathlib import Path

import numpy as np

from upright.methods.calibration import calibration_from_records

HERE = Path(__file__).resolve().parent
records = [json.loads(line) for line in open(HERE / "three_folds.jsonl")]
refit, scored, hits = [], [], []
for k in (0, 1, 2):
    curves = calibration_from_records([r for r in records if r["fold"] != k], f"folds other than {k}")
    for r in records:
        if r["row"] == "network:e8r1" and r["fold"] == k:
            refit.append(curves("network", r["score"])[0])
            scored.append(r["confidence"])
            hits.append(r["error_deg"] <= 5)
refit, scored, hits = np.array(refit), np.array(scored), np.array(hits)
print(f"network:e8r1, {hits.size} answers, within 5° on {hits.mean():.3f}")
for name, c in (
    ("as scored (curves of the previous refiner's answers)", scored),
    ("refitted, leave-one-fold-out", refit),
):
    print(f"  {name}: mean confidence {c.mean():.3f}, Brier {np.mean((c - hits) ** 2):.4f}")
