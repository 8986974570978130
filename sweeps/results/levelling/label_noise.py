"""How far from level are the trainable panoramas' labels? Three independent readings per set (issue 28).

1. The line method's answers on two tilted copies of each file (the default's out-of-fold Manhattan answers at
   ±30° and ±60°, cv/three_folds.jsonl), each rotated back into the file's own frame: if the error were the
   method's, the two would scatter; if it is the file's residual tilt, they agree with each other and not with
   the label.
2. The untilted reading of the levels file (`upright level`, conf/data/levels/real_trainable.json) against both.
3. The network alone (out of fold, which never reads lines) against the label and against the lines' reading.

    python sweeps/results/levelling/label_noise.py > sweeps/results/levelling/label_noise.txt
"""

import collections
import json
import statistics

import torch

from upright.geometry import rotation_matrix, up_vector

ROWS = "sweeps/results/real_lite0_fine_hr/cv/three_folds.jsonl"
LEVELS = "conf/data/levels/real_trainable.json"
t = lambda x: torch.tensor(x, dtype=torch.float64)  # noqa: E731
ZENITH = t([0.0, 0.0, 1.0])


def in_file_frame(r: dict) -> torch.Tensor:
    """The answer's up vector rotated back into the untilted file's frame."""
    return rotation_matrix(t(r["gt_pitch"]), t(r["gt_roll"])).T @ up_vector(t(r["pitch"]), t(r["roll"]))


def angle(a: torch.Tensor, b: torch.Tensor) -> float:
    return float(torch.rad2deg(torch.acos((a @ b / (a.norm() * b.norm())).clamp(-1, 1))))


rows = [json.loads(line) for line in open(ROWS)]
levels = json.load(open(LEVELS))["levels"]
stem_to_key = {k.split("/", 1)[1]: k for k in levels}
collection = {}
for r in rows:
    collection.setdefault(r["name"], None)
lines = collections.defaultdict(dict)
network = collections.defaultdict(dict)
for r in rows:
    if r["row"] == "default" and r["source"] == "manhattan":
        lines[r["name"]][r["range"]] = in_file_frame(r)
    if r["row"] == "network:e8r1":
        network[r["name"]][r["range"]] = in_file_frame(r)

import glob  # noqa: E402
import os  # noqa: E402

for folder in sorted(glob.glob("../shared/data/real_panoramas_train*")):
    for f in os.listdir(folder):
        collection[os.path.splitext(f)[0]] = os.path.basename(folder)

table = collections.defaultdict(lambda: collections.defaultdict(list))
for name, readings in lines.items():
    s = collection.get(name)
    if 30 in readings and 60 in readings:
        a, b = readings[30], readings[60]
        table[s]["tilted readings: each other"].append(angle(a, b))
        table[s]["tilted readings: label"] += [angle(a, ZENITH), angle(b, ZENITH)]
        key = stem_to_key.get(name)
        if key:
            u0 = up_vector(t(levels[key]["pitch"]), t(levels[key]["roll"]))
            table[s]["untilted reading: tilted readings"] += [angle(u0, a), angle(u0, b)]
            table[s]["untilted reading: label"].append(angle(u0, ZENITH))
        for rng, v in network[name].items():
            other = readings[60 if rng == 30 else 30]  # the lines' reading of the *other* tilt
            table[s]["network: label"].append(angle(v, ZENITH))
            table[s]["network: lines (other tilt)"].append(angle(v, other))

print("median angle (degrees) between readings of each file's up direction, in the file's own frame; n in ()")
for s, cols in sorted(table.items()):
    print(f"\n{s}")
    for k, v in cols.items():
        within2 = sum(x <= 2 for x in v) / len(v)
        print(f"  {k:36s} {statistics.median(v):5.2f}  (n={len(v):3d}, within 2°: {within2:.2f})")
