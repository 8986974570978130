"""OOF answers of folds 0/1 scored against levelled truth: where the line method is sure (>= 0.5) of an untilted
file's residual tilt (residuals.json), the true up of its tilted copy is R(gt) · up(residual). From the repository
root: python sweeps/results/real_lite0/probes/rescore.py sweeps/results/real_lite0/p2_fold0.jsonl ..._fold1.jsonl"""

import json
import sys

import numpy as np
import torch

from upright.geometry import rotation_matrix, up_vector

res = json.load(open("sweeps/results/real_lite0/probes/residuals.json"))
rows = [json.loads(line) for path in sys.argv[1:] for line in open(path)]


def t(x: float) -> torch.Tensor:
    return torch.tensor(x, dtype=torch.float64)


def levelled_error(r: dict, v: dict) -> float:
    ans = up_vector(t(r["pitch"]), t(r["roll"])).numpy()
    sure = v.get("confidence", 0) >= 0.5
    u = up_vector(t(v["pitch"]), t(v["roll"])).numpy() if sure else np.array([0.0, 0.0, 1.0])
    truth = rotation_matrix(t(r["gt_pitch"]), t(r["gt_roll"])).numpy() @ u
    return float(np.degrees(np.arccos(np.clip(ans @ truth, -1, 1))))


for row in ("default", "network:e8r1"):
    for s in sorted({v["set"] for v in res.values()}):
        for kind in ("indoor", "outdoor"):
            e0, e1 = [], []
            for r in rows:
                v = res.get(r["name"])
                if r["row"] == row and v is not None and v["set"] == s and r["kind"] == kind:
                    e0.append(r["error_deg"])
                    e1.append(levelled_error(r, v))
            if e0:
                e0, e1 = np.array(e0), np.array(e1)
                print(
                    f"{row:13s} {s:22s} {kind:8s} n={len(e0):3d} acc2 {np.mean(e0 <= 2):.2f} -> {np.mean(e1 <= 2):.2f}"
                    f"  acc5 {np.mean(e0 <= 5):.2f} -> {np.mean(e1 <= 5):.2f}"
                    f"  med {np.median(e0):.2f} -> {np.median(e1):.2f}"
                )
