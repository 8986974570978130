"""The skyline fit with its gates off, around the default's answer, on every outdoor sample of folds 0/1: how often
its normal is within 2° / 5°, against the default, by the fit's RMS and coverage."""

import json

import numpy as np
import torch

from upright.benchmarks.real import _error_deg, _tilted_sets, default_arguments
from upright.classical import skyline
from upright.geometry import up_vector

R = "sweeps/results/real_lite0/"
cfg = skyline.SkylineConfig(min_coverage=0.0, max_rms_deg=99.0, max_elevation_deg=90.0)
rows = []
for k in (0, 1):
    recs = [json.loads(line) for line in open(R + f"p2_fold{k}.jsonl")]
    base = {(r["name"], r["range"]): r for r in recs if r["row"] == "default" and r["kind"] == "outdoor"}
    args = default_arguments()
    args.root, args.split, args.seeds = "../shared/data/real_panoramas_train*", f"fold:{k}/3", 1
    for s in _tilted_sets(args)[0]:
        b = base.get((s["name"], s["range"]))
        if b is None:
            continue
        prior = up_vector(torch.tensor(b["pitch"], dtype=torch.float64), torch.tensor(b["roll"], dtype=torch.float64))
        fit = skyline.skyline_up(s["image"], prior.numpy(), cfg)
        if fit is None:
            rows.append((b["source"], b["error_deg"], np.nan, 0, np.nan, np.nan))
        else:
            rows.append(
                (b["source"], b["error_deg"], _error_deg(fit.up, s), fit.coverage, fit.rms_deg, fit.elevation_deg)
            )
A = np.array([r[1:] for r in rows], dtype=float)
src = np.array([r[0] for r in rows])
for name, m in [("all", np.ones(len(A), bool)), ("prior", src == "prior")]:
    print(name, len(A[m]))
    for rms in (0.6, 1.0, 1.5, 2.0, 3.0):
        for cov in (0.6, 0.4):
            g = m & (A[:, 4] <= rms) & (A[:, 2] >= cov)
            if g.sum():
                sky, base = A[g, 1], A[g, 0]
                print(
                    f"  rms<={rms} cov>={cov}: n={g.sum()} sky acc2 {np.mean(sky < 2):.2f} acc5 {np.mean(sky < 5):.2f}"
                    f" base acc2 {np.mean(base < 2):.2f} acc5 {np.mean(base < 5):.2f}"
                )
