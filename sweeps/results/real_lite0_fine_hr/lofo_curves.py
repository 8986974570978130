"""Leave-one-fold-out curves for scoring the fold refiners: for fold K, the curves fitted on the other two folds'
answers of ``sweeps/results/real_lite0/recal/three_folds.jsonl`` (the two-view curves kept from the shipped
file), saved beside a link to fold K's prior so that ``upright benchmark real --ckpt`` finds them. From the
repository root:

    python sweeps/results/real_lite0_fine_hr/lofo_curves.py outputs/lite0_ref/eval
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from upright.methods.calibration import Calibration, calibration_from_records

RECORDS = Path("sweeps/results/real_lite0/recal/three_folds.jsonl")
SHIPPED = Path("upright/weights/real_lite0.calibration.json")


def main(out: Path) -> None:
    records = [json.loads(line) for line in RECORDS.read_text().splitlines()]
    shipped = Calibration.load(SHIPPED)
    for k in (0, 1, 2):
        curves = calibration_from_records([r for r in records if r["fold"] != k], f"folds other than {k}")
        for name, curve in shipped.curves.items():
            if name.startswith("network_two_view"):
                curves.curves[name] = curve
        curves.save(out / f"prior_lofo{k}.calibration.json")
        link = out / f"prior_lofo{k}.pt"
        if not link.is_symlink():  # a link to a fold prior not yet trained dangles: keep it
            link.symlink_to(Path(f"../../lite0_eval/fold{k}.pt"))
        print(f"fold {k}: {len([r for r in records if r['fold'] != k])} answers -> {link}")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
