"""The answers the curves are refitted on: per fold, the network:e8r1 row and the default row of the current code
(fold 0 and 1 default rows re-scored today, fold 2 network row scored today). From the repository root:
python sweeps/results/real_lite0/recal/combine.py"""

import json

R = "sweeps/results/real_lite0/"
picks = [
    (0, R + "p2_fold0.jsonl", "network:e8r1"),
    (0, R + "recal/fold0_1k_now.jsonl", "default"),
    (1, R + "p2_fold1.jsonl", "network:e8r1"),
    (1, R + "recal/fold1_default_now.jsonl", "default"),
    (2, R + "recal/fold2_network.jsonl", "network:e8r1"),
    (2, R + "p2_fold2.jsonl", "default"),
]
with open(R + "recal/three_folds.jsonl", "w") as out:
    for fold, path, row in picks:
        for line in open(path):
            record = json.loads(line)
            if record["row"] == row:
                out.write(json.dumps({**record, "fold": fold}) + "\n")
