"""The answers the curves are refitted on with the pretrained refiner: per fold K, the network:e8r1 and default
rows of fold K scored by its own prior and its own refiner (both trained without fold K) under curves fitted on
the other folds' earlier answers (``lofo_fold{K}.jsonl`` here, ``../score_lofo.sh``). From the repository root:

    python sweeps/results/real_lite0_fine_hr/cv/combine.py     # → three_folds.jsonl here
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
with open(HERE / "three_folds.jsonl", "w") as out:
    for fold in (0, 1, 2):
        for line in open(HERE / f"lofo_fold{fold}.jsonl"):
            record = json.loads(line)
            if record["row"] in ("network:e8r1", "default"):
                out.write(json.dumps({**record, "fold": fold}) + "\n")
