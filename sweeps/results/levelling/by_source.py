"""Where the cross-validated default loses acc@2: out-of-fold answers split by folder, scene kind and the evidence
that answered (`source`: manhattan = line evidence, horizon, prior = the network's refined answer).

    python sweeps/results/levelling/by_source.py [ANSWERS.jsonl] [ROOTS_GLOB]

Defaults: the three folds of the levelled chain (`three_folds_levelled.jsonl`) and
`../shared/data/real_panoramas_train*` (only the file names are read, to know each panorama's folder).
"""

import collections
import glob
import json
import os
import sys

answers = sys.argv[1] if len(sys.argv) > 1 else "sweeps/results/levelling/three_folds_levelled.jsonl"
roots = sys.argv[2] if len(sys.argv) > 2 else "../shared/data/real_panoramas_train*"
folder = {
    os.path.splitext(os.path.basename(f))[0]: os.path.basename(os.path.dirname(f)) for f in glob.glob(f"{roots}/*")
}
counts: dict[tuple, list[int]] = collections.defaultdict(lambda: [0, 0, 0])
with open(answers) as lines:
    for answer in map(json.loads, lines):
        if answer["row"] != "default":
            continue
        key = (folder.get(answer["name"], "?"), answer["kind"], answer["source"])
        counts[key][0] += 1
        counts[key][1] += answer["error_deg"] <= 2.0
        counts[key][2] += answer["error_deg"] <= 5.0
print("| folder | kind | answered by | samples (±30° and ±60°) | acc@2 | acc@5 |")
print("|---|---|---|---|---|---|")
for (name, kind, source), (n, within2, within5) in sorted(counts.items()):
    print(f"| {name} | {kind} | {source} | {n} | {within2 / n:.2f} | {within5 / n:.2f} |")
