"""The rejected blend: each line answer of the default (``wide_3folds_default.jsonl``) averaged with the network's
refined answer, weighted k·(σ_line/σ_prior)² (σ_line from the fold's curve at the answer's score, σ_prior the σ
the line evidence was sought with), acc@2 / acc@5 by label quality. From the repository root:

    python sweeps/results/hybrid_levers/blend.py 'DIR/prior_lofo{fold}.calibration.json' > blend.txt
"""

import glob
import json
import os
import sys

import numpy as np

from upright.methods import Calibration, Estimate

ANSWERS = "sweeps/results/hybrid_levers/wide_3folds_default.jsonl"
CLEAN = ("real_panoramas_train", "real_panoramas_train2")  # labels within 0.5–0.8° of what the lines read

curves = {k: Calibration.load(sys.argv[1].format(fold=k)) for k in (0, 1, 2)}
folder = {}
for root in glob.glob("../shared/data/real_panoramas_train*"):
    for f in os.listdir(root):
        folder[os.path.splitext(f)[0]] = os.path.basename(root)
answers = [json.loads(line) for line in open(ANSWERS)]
print("| k | ±30° clean acc@2 / acc@5 | ±30° _train3+4 | ±60° clean | ±60° _train3+4 |\n|---|---|---|---|---|")
for k in (0.0, 1.0, 2.0, 4.0):
    cells = {}
    for r in answers:
        error = r["error_deg"]
        if r["source"] in ("manhattan", "horizon") and r["score"] is not None:
            _, sigma_line = curves[r["fold"]](r["source"], r["score"])
            up = np.asarray(r["up"]) + k * (sigma_line / r["prior_sigma_deg"]) ** 2 * np.asarray(r["prior_up"])
            truth = Estimate.from_angles(r["gt_pitch"], r["gt_roll"]).up
            error = float(np.degrees(np.arccos(np.clip(up @ truth / np.linalg.norm(up), -1, 1))))
        cells.setdefault((r["range"], folder[r["name"]] in CLEAN), []).append(error)
    row = [f"{np.mean(np.array(cells[(g, c)]) <= 2):.3f} / {np.mean(np.array(cells[(g, c)]) <= 5):.3f}"
           for g in (30, 60) for c in (True, False)]  # fmt: skip
    print(f"| {k:g} | " + " | ".join(row) + " |")
