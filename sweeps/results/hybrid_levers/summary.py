"""Pooled out-of-fold figures of default answers with 95 % bootstrap intervals over panoramas, the answers more
than 12° off at confidence ≥ 0.7, and the Brier score of the confidence as P(error ≤ 5°).

    python sweeps/results/hybrid_levers/summary.py NAME=ANSWERS.jsonl [NAME=ANSWERS.jsonl ...]
"""

import json
import sys

import numpy as np


def interval(errors: np.ndarray, names: np.ndarray, limit: float, rng: np.random.Generator) -> tuple[float, float]:
    panoramas = np.unique(names)
    index = {p: np.flatnonzero(names == p) for p in panoramas}
    draws = []
    for _ in range(2000):
        pick = np.concatenate([index[p] for p in rng.choice(panoramas, len(panoramas))])
        draws.append(np.mean(errors[pick] <= limit))
    return float(np.percentile(draws, 2.5)), float(np.percentile(draws, 97.5))


for arg in sys.argv[1:]:
    label, path = arg.split("=", 1)
    rows = [r for r in map(json.loads, open(path)) if r.get("row", "default") == "default"]
    print(f"## {label}")
    for rng_deg in (30, 60):
        for group in ("all", "outdoor"):
            mine = [r for r in rows if r["range"] == rng_deg and group in ("all", r["kind"])]
            e = np.array([r["error_deg"] for r in mine])
            c = np.array([r["confidence"] for r in mine])
            names = np.array([r["name"] for r in mine])
            rng = np.random.default_rng(0)
            lo2, hi2 = interval(e, names, 2.0, rng)
            lo5, hi5 = interval(e, names, 5.0, rng)
            gross = int(np.sum((e > 12) & (c >= 0.7)))
            brier = float(np.mean((c - (e <= 5)) ** 2))
            print(
                f"±{rng_deg} {group:8s} n={len(e)}  acc@2 {np.mean(e <= 2):.3f} [{lo2:.2f}, {hi2:.2f}]  "
                f"acc@5 {np.mean(e <= 5):.3f} [{lo5:.2f}, {hi5:.2f}]  median {np.median(e):.2f}°  "
                f">12° at ≥0.7: {gross}  Brier {brier:.4f}"
            )
    print()
