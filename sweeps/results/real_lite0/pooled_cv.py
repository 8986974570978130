"""The default out of fold over all three folds (304 panoramas × 1 tilt per range), with 95 % bootstrap intervals
that draw whole panoramas. From the repository root: python sweeps/results/real_lite0/pooled_cv.py"""

import json

import numpy as np

R = "sweeps/results/real_lite0/"
rows = [json.loads(line) for k in (0, 1, 2) for line in open(R + f"p2_fold{k}.jsonl")]
rows = [r for r in rows if r["row"] == "default"]
rng = np.random.default_rng(0)
for group in ("all", "outdoor", "indoor"):
    for k in (30, 60):
        rs = [r for r in rows if r["range"] == k and group in ("all", r["kind"])]
        e = np.array([r["error_deg"] for r in rs])
        draws = rng.integers(0, len(e), size=(2000, len(e)))
        cells = []
        for t in (2, 5):
            boot = np.mean(e[draws] <= t, axis=1)
            low, high = np.quantile(boot, [0.025, 0.975])
            cells.append(f"acc@{t} {np.mean(e <= t):.2f} [{low:.2f}, {high:.2f}]")
        print(f"±{k} {group:8s} n={len(e)}  " + "  ".join(cells) + f"  median {np.median(e):.2f}°")
