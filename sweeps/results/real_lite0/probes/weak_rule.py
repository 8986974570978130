"""Line answers of the default (folds 0/1, pass 2) by their turn from the prior's final answer (the network row's
answer) and their score; then the answers > 12° off at confidence >= 0.7 before and after the weak rule
(score < 0.15 and turn > 6° -> confidence <= 0.5). From the repository root."""

import json

import numpy as np
import torch

from upright.geometry import up_vector

R = "sweeps/results/real_lite0/"
rows = [json.loads(line) for k in (0, 1) for line in open(R + f"p2_fold{k}.jsonl")]
net = {(r["name"], r["range"]): r for r in rows if r["row"] == "network:e8r1"}


def up(p, r):
    return up_vector(torch.tensor(p, dtype=torch.float64), torch.tensor(r, dtype=torch.float64)).numpy()


def turn(r):
    n = net[(r["name"], r["range"])]
    return float(np.degrees(np.arccos(np.clip(up(r["pitch"], r["roll"]) @ up(n["pitch"], n["roll"]), -1, 1))))


lines = [r for r in rows if r["row"] == "default" and r["source"] in ("manhattan", "horizon")]
A = np.array([(turn(r), r["error_deg"], r["score"]) for r in lines])
for lo, hi in [(0, 2), (2, 4), (4, 6), (6, 8), (8, 12), (12, 90)]:
    s = (A[:, 0] >= lo) & (A[:, 0] < hi)
    print(f"turn [{lo},{hi})°: n={s.sum():3d} acc@5 {np.mean(A[s, 1] < 5):.2f} >12° {np.sum(A[s, 1] > 12)}")
for slo, shi in [(0, 0.15), (0.15, 2)]:
    s = (A[:, 0] >= 6) & (A[:, 2] >= slo) & (A[:, 2] < shi)
    print(
        f"turn >= 6°, score [{slo},{shi}): n={s.sum()} acc@2 {np.mean(A[s, 1] < 2):.2f}"
        f" acc@5 {np.mean(A[s, 1] < 5):.2f} >12° {np.sum(A[s, 1] > 12)}"
    )
for rule in (False, True):
    gross = {30: 0, 60: 0}
    for r in rows:
        if r["row"] != "default":
            continue
        c = r["confidence"]
        if rule and r["source"] in ("manhattan", "horizon") and r["score"] < 0.15 and turn(r) > 6:
            c = min(c, 0.5)
        gross[r["range"]] += int(r["error_deg"] > 12 and c >= 0.7)
    print("weak rule" if rule else "without  ", "answers > 12° off at confidence >= 0.7 (±30, ±60):", gross)
