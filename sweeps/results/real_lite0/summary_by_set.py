"""Per-sample files -> acc@2 / acc@5 / median / within 12° / answers > 12° off at confidence >= 0.7, per row, range and
group (all, indoor, outdoor; old = _train + _train2, new = _train3 + _train4). From the repository root:
python sweeps/results/real_lite0/summary_by_set.py FILES"""

import glob
import json
import os
import sys
from collections import defaultdict

import numpy as np

folder = {}
for d in sorted(glob.glob("../shared/data/real_panoramas_train*")):
    for f in os.listdir(d):
        folder[os.path.splitext(f)[0]] = os.path.basename(d)
records = [json.loads(line) for path in sys.argv[1:] for line in open(path) if line.strip()]
groups = defaultdict(list)
for r in records:
    new = "new" if folder.get(r["name"], "").endswith(("train3", "train4")) else "old"
    for g in ("all", r["kind"], new):
        groups[(r["row"], r["range"], g)].append(r)
print(f"{'row':16s} {'rng':>4s} {'group':8s} {'n':>4s} {'acc2':>5s} {'acc5':>5s} {'med':>6s}", end=" ")
print(f"{'≤12':>5s} {'gross@.7':>8s}")
for (row, rng, g), rs in sorted(groups.items()):
    e = np.array([r["error_deg"] for r in rs])
    c = np.array([r["confidence"] for r in rs])
    gross = int(((e > 12) & (c >= 0.7)).sum())
    print(
        f"{row:16s} {rng:4d} {g:8s} {len(rs):4d} {np.mean(e <= 2):5.2f} {np.mean(e <= 5):5.2f} "
        f"{np.median(e):6.2f} {np.mean(e <= 12):5.2f} {gross:8d}"
    )
