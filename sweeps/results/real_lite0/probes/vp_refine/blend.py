"""Does blending the hybrid's line answer toward the network's prior (weight w) help at 2°?

    python sweeps/results/real_lite0/probes/vp_refine/blend.py outputs/lite0_ref/eval/fold0_ref.jsonl

Input: ``upright benchmark real --rows network:e8r1,default --per-sample`` of one fold. For the default's line
answers (``manhattan``, ``horizon``) within 6° of the network's, the normalised mix (1−w)·line + w·network,
per bin of the line score.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from upright.geometry import up_vector

WEIGHTS = (0.0, 0.25, 0.5)


def up(pitch: float, roll: float) -> np.ndarray:
    return up_vector(float(pitch), float(roll)).double().numpy()


def angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b, -1, 1))))


def main(path: str) -> None:
    records = [json.loads(line) for line in open(path)]
    network = {(r["name"], r["range"]): r for r in records if r["row"] == "network:e8r1"}
    rows = []
    for r in records:
        if r["row"] != "default" or r["source"] not in ("manhattan", "horizon"):
            continue
        n = network[(r["name"], r["range"])]
        truth, line, prior = up(r["gt_pitch"], r["gt_roll"]), up(r["pitch"], r["roll"]), up(n["pitch"], n["roll"])
        mixed = [(1 - w) * line + w * prior for w in WEIGHTS]
        rows.append((r["score"], angle(line, prior), *(angle(m / np.linalg.norm(m), truth) for m in mixed)))
    table = np.array(rows)
    for low, high in ((0, 0.15), (0.15, 0.3), (0.3, 0.6), (0.6, 10)):
        m = (table[:, 0] >= low) & (table[:, 0] < high) & (table[:, 1] < 6)
        cells = [
            f"w{w}: acc2 {np.mean(table[m, 2 + i] <= 2):.2f} med {np.median(table[m, 2 + i]):.2f}"
            for i, w in enumerate(WEIGHTS)
        ]
        print(f"score [{low}, {high}) n={m.sum():3d} " + " ".join(cells))


if __name__ == "__main__":
    main(sys.argv[1])
