"""The answers of the default with two refinement steps, for its curves: per fold K, the ``network:e8r2`` row and the
``hybrid:e8r2`` row (renamed ``default``, which it is once ``refine_steps: 2`` ships) of ``r2_fold{K}.jsonl``. From
the repository root:

    python sweeps/results/real_lite0_fine_hr/r2/combine.py     # → three_folds.jsonl here
    python sweeps/results/real_lite0/recal/recalibrate.py \
        --records sweeps/results/real_lite0_fine_hr/r2/three_folds.jsonl
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
with open(HERE / "three_folds.jsonl", "w") as out:
    for fold in (0, 1, 2):
        for line in open(HERE / f"r2_fold{fold}.jsonl"):
            record = json.loads(line)
            if record["row"] in ("network:e8r2", "hybrid:e8r2"):
                row = "default" if record["row"] == "hybrid:e8r2" else record["row"]
                out.write(json.dumps({**record, "row": row, "fold": fold}) + "\n")
