"""The answers a set of curves is refitted on: per fold K, two rows of fold K's per-sample answers, each fold
scored by its own prior and its own refiner (both trained without fold K), tagged with ``fold``; a row spelt
``ROW=NAME`` is written as ``NAME`` (the two-step hybrid as ``default``, which it would be once shipped). From the
repository root:

    # the refine_steps=1 answers (``lofo_fold{K}.jsonl`` here, ``../score_lofo.sh``) → three_folds.jsonl here
    python sweeps/results/real_lite0_fine_hr/cv/combine.py
    # the refine_steps=2 answers (``../r2/r2_fold{K}.jsonl``, ``../r2/score_r2.sh``) → ../r2/three_folds.jsonl
    python sweeps/results/real_lite0_fine_hr/cv/combine.py --rows network:e8r2,hybrid:e8r2=default \\
        --folds 'sweeps/results/real_lite0_fine_hr/r2/r2_fold{}.jsonl' \\
        --out sweeps/results/real_lite0_fine_hr/r2/three_folds.jsonl
"""

import argparse
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
parser = argparse.ArgumentParser()
parser.add_argument("--folds", default=str(HERE / "lofo_fold{}.jsonl"), help="per-fold files, {} = the fold")
parser.add_argument("--rows", default="network:e8r1,default", help="ROW or ROW=NAME, comma-separated")
parser.add_argument("--out", type=Path, default=HERE / "three_folds.jsonl")
args = parser.parse_args()
names = dict((spec.split("=") + [spec])[:2] for spec in args.rows.split(","))  # row -> the name written
with open(args.out, "w") as out:
    for fold in (0, 1, 2):
        for line in open(args.folds.format(fold)):
            record = json.loads(line)
            if record["row"] in names:
                out.write(json.dumps({**record, "row": names[record["row"]], "fold": fold}) + "\n")
