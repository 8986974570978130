"""Per-sample answers scored two ways: against the labels (the file taken as level) and against levelled truth.

Levelled truth: where the levels file reads a file's residual tilt (conf/data/levels/real_trainable.json), the
true up of its tilted copy is R(gt)·up(residual) instead of R(gt)·ẑ; elsewhere the label stands. That view
flatters whatever reads lines (the levels come from the line method), so it is quoted for the network alone and
beside the label view, never instead of it.

    python sweeps/results/levelling/rescore.py NAME=ANSWERS.jsonl [NAME=ANSWERS.jsonl ...]
"""

import glob
import json
import os
import sys

import numpy as np
import torch

from upright.geometry import rotation_matrix, up_vector

LEVELS = "conf/data/levels/real_trainable.json"
CLEAN = ("real_panoramas_train", "real_panoramas_train2")  # line residual 0.5 / 0.8° against 1.3 / 2.0°
t = lambda x: torch.tensor(x, dtype=torch.float64)  # noqa: E731

levels = json.load(open(LEVELS))["levels"]
residual = {k.split("/", 1)[1]: v for k, v in levels.items()}
collection = {}
for folder in sorted(glob.glob("../shared/data/real_panoramas_train*")):
    for f in os.listdir(folder):
        collection[os.path.splitext(f)[0]] = os.path.basename(folder)


def errors(r: dict) -> tuple[float, float]:
    answer = up_vector(t(r["pitch"]), t(r["roll"])).numpy()
    v = residual.get(r["name"])
    u = up_vector(t(v["pitch"]), t(v["roll"])).numpy() if v else np.array([0.0, 0.0, 1.0])
    truth = rotation_matrix(t(r["gt_pitch"]), t(r["gt_roll"])).numpy() @ u
    return r["error_deg"], float(np.degrees(np.arccos(np.clip(answer @ truth, -1, 1))))


def line(label: str, e: np.ndarray) -> str:
    accuracy = f"acc@2 {np.mean(e <= 2):.2f}  acc@5 {np.mean(e <= 5):.2f}"
    return f"{label:38s} n={len(e):3d}  {accuracy}  median {np.median(e):.2f}°"


runs = dict(arg.split("=", 1) for arg in sys.argv[1:])
for run, path in runs.items():
    rows = [json.loads(x) for x in open(path)]
    for row in sorted({r["row"] for r in rows}):
        print(f"## {run}  {row}")
        for rng in sorted({r["range"] for r in rows}):
            mine = [r for r in rows if r["row"] == row and r["range"] == rng]
            raw, lev = map(np.array, zip(*(errors(r) for r in mine), strict=True))
            clean = np.array([collection.get(r["name"]) in CLEAN for r in mine])
            print(line(f"±{rng} labels, all", raw))
            print(line(f"±{rng} labels, _train + _train2", raw[clean]))
            print(line(f"±{rng} labels, _train3 + _train4", raw[~clean]))
            print(line(f"±{rng} levelled truth, all", lev))
            print(line(f"±{rng} levelled truth, _train3 + _train4", lev[~clean]))
        print()
