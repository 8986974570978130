"""A row out of fold over all three folds (304 panoramas × 1 tilt per range), with 95 % bootstrap intervals
that draw samples. From the repository root:

    python sweeps/results/real_lite0/pooled_cv.py                         # the default of p2_fold{0,1,2}.jsonl
    python sweeps/results/real_lite0/pooled_cv.py --row network:e8r1 FILE...   # any row of any per-sample files
"""

import argparse
import json

import numpy as np

R = "sweeps/results/real_lite0/"
parser = argparse.ArgumentParser()
parser.add_argument("files", nargs="*", default=[R + f"p2_fold{k}.jsonl" for k in (0, 1, 2)])
parser.add_argument("--row", default="default")
args = parser.parse_args()
rows = [json.loads(line) for path in args.files for line in open(path)]
rows = [r for r in rows if r["row"] == args.row]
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
        gross = sum(r["error_deg"] > 12 and r["confidence"] >= 0.7 for r in rs)
        print(
            f"±{k} {group:8s} n={len(e)}  " + "  ".join(cells) + f"  median {np.median(e):.2f}°  >12° at ≥0.7: {gross}"
        )
