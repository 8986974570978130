"""The shipped curves refitted on all three folds (issue 28), and what that changes, read out of fold.

    python sweeps/results/real_lite0/recal/recalibrate.py [--write upright/weights/real_lite0.calibration.json]

Input: ``three_folds.jsonl`` here, per fold the ``network:e8r1`` row and the ``default`` row of the current code
(``combine.py``). The shipped curves were fitted on folds 0 and 1 only. Leave-one-fold-out: for each fold, curves
fitted on the other two folds' answers (:func:`upright.methods.calibration.calibration_from_records`) rate that
fold's default answers (a line answer the hybrid capped at 0.5 stays capped), so every confidence below is read
on answers its curves never saw. ``--write`` fits on all three folds and replaces the curves of the calibration
file except the two ``--ensemble 1`` ones (``network_two_view*``, fitted on their own rows).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from upright.benchmarks.real import reliability
from upright.methods.calibration import Calibration, calibration_from_records, network_row

HERE = Path(__file__).resolve().parent
CAP = 0.5  # the hybrid's far_confidence: a weak or far line answer is capped there whatever its curve says


def rated(records: list[dict], calibration: Calibration) -> np.ndarray:
    out = []
    for r in records:
        confidence = calibration(r["source"], r["score"])[0] if r.get("score") is not None else r["confidence"]
        if r["source"] != "prior" and abs(r["confidence"] - CAP) < 1e-9:
            confidence = min(confidence, CAP)
        out.append(confidence)
    return np.asarray(out)


def report(name: str, confidence: np.ndarray, errors: np.ndarray, ranges: np.ndarray) -> None:
    hits = errors <= 5.0
    gross = {int(k): int(((errors > 12) & (confidence >= 0.7) & (ranges == k)).sum()) for k in (30, 60)}
    print(f"{name}: Brier {np.mean((confidence - hits) ** 2):.4f}, answers > 12° off at confidence >= 0.7 {gross}")
    for b in reliability(confidence, errors):
        if b["n"]:
            print(f"  [{b['low']:.1f}, {b['high']:.1f}) n={b['n']:3d} mean confidence {b['confidence']:.3f} "
                  f"acc@5 {b['acc@5']:.3f}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--records", type=Path, default=HERE / "three_folds.jsonl", help="answers with a 'fold'")
    parser.add_argument("--write", type=Path, default=None)
    args = parser.parse_args()
    records = [json.loads(line) for line in args.records.read_text().splitlines()]
    default = [r for r in records if r["row"] == "default"]
    errors = np.array([r["error_deg"] for r in default])
    ranges = np.array([r["range"] for r in default])
    report(
        "as scored (each fold with the curves it was scored with)",
        np.array([r["confidence"] for r in default]),
        errors,
        ranges,
    )
    out_of_fold = np.empty(len(default))
    for k in (0, 1, 2):
        others = [r for r in records if r["fold"] != k]
        curves = calibration_from_records(others, f"folds other than {k}")
        mine = [i for i, r in enumerate(default) if r["fold"] == k]
        out_of_fold[mine] = rated([default[i] for i in mine], curves)
    report("refitted, leave-one-fold-out", out_of_fold, errors, ranges)
    if args.write:
        fitted = calibration_from_records(records, "")
        shipped = Calibration.load(args.write)
        for name, curve in shipped.curves.items():
            if name.startswith("network_two_view"):
                fitted.curves[name] = curve
        fitted.description = (
            f"fitted on {len(records)} out-of-fold answers of all three folds ({network_row()} and default rows; "
            f"{args.records.resolve().relative_to(Path.cwd().resolve())}); network_two_view and "
            "network_two_view_initial on their own network:e1r1 rows (sweeps/results/two_view/oof/)"
        )
        fitted.save(args.write)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
