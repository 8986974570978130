"""The registered refinement-move cap (README here) measured on the out-of-fold answers of the three folds.

    python sweeps/results/move_cap/measure.py [--threshold 15] [--cap 0.5]

Inputs: ``network_fold{0,1}.jsonl`` here (the ``network:e8r1`` rows of folds 0 and 1 re-scored for their
``refine_move_deg``; the same answers as before, to the bit) and ``../levelling/fold{0,1,2}_levelled.jsonl`` (fold
2's network rows, scored with it, and every fold's ``default`` rows), each fold scored by its own prior, its
levelled refiner and curves fitted on the other folds. The cap changes no answer, only confidences: a
``network`` answer, and a default answer that kept its prior (``source == "prior"``), moved further than the
threshold by the refinement step gets at most the cap.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def read(path: Path, row: str) -> list[dict]:
    return [r for r in map(json.loads, path.read_text().splitlines()) if r["row"] == row]


def load(kind: str) -> list[dict]:
    levelled = [HERE.parent / "levelling" / f"fold{k}_levelled.jsonl" for k in range(3)]
    if kind == "default":
        return [r for path in levelled for r in read(path, "default")]
    rescored = [HERE / f"network_fold{k}.jsonl" for k in (0, 1)]
    return [r for path in [*rescored, levelled[2]] for r in read(path, "network:e8r1")]


def key(r: dict) -> tuple:
    return r["name"], r["range"], r["seed"]


def summary(name: str, records: list[dict], before: np.ndarray, after: np.ndarray, touched: np.ndarray) -> None:
    errors = np.asarray([r["error_deg"] for r in records])
    ranges = np.asarray([r["range"] for r in records])
    hits = errors <= 5.0
    print(f"## {name}: {len(records)} answers, {int(touched.sum())} capped")
    if touched.any():
        e = errors[touched]
        print(
            f"  capped answers: within 5° {hits[touched].mean():.2f}, within 2° {(e <= 2).mean():.2f}, "
            f"median error {np.median(e):.2f}°, confidence before mean {before[touched].mean():.2f}"
        )
        for r, c in zip([r for r, t in zip(records, touched, strict=True) if t], before[touched], strict=True):
            print(
                f"    {r['name']:28s} ±{r['range']} error {r['error_deg']:6.2f}° move {r['move']:6.2f}° "
                f"confidence {c:.2f}"
            )
    for label, conf in (("before", before), ("after", after)):
        gross = {k: int(((errors > 12) & (conf >= 0.7) & (ranges == k)).sum()) for k in (30, 60)}
        brier = float(np.mean((conf - hits) ** 2))
        print(
            f"  {label}: > 12° off at confidence ≥ 0.7: ±30 {gross[30]}, ±60 {gross[60]}; Brier {brier:.4f}; "
            f"mean confidence {conf.mean():.3f} (within 5°: {hits.mean():.3f})"
        )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--threshold", type=float, default=15.0)
    parser.add_argument("--cap", type=float, default=0.5)
    args = parser.parse_args()
    network = load("network")
    moves = {key(r): r["refine_move_deg"] for r in network}
    moved = np.asarray([r["refine_move_deg"] for r in network])
    print(
        f"refine_move_deg over {moved.size} network answers: median {np.median(moved):.2f}°, "
        f"p90 {np.percentile(moved, 90):.2f}°, p99 {np.percentile(moved, 99):.2f}°, max {moved.max():.2f}°; "
        f"> {args.threshold:g}°: {int((moved > args.threshold).sum())}"
    )
    for r in network:
        r["move"] = r["refine_move_deg"]
    before = np.asarray([r["confidence"] for r in network])
    touched = moved > args.threshold
    summary("network alone (e8r1)", network, before, np.where(touched, np.minimum(before, args.cap), before), touched)
    default = load("default")
    for r in default:
        r["move"] = moves[key(r)]
    before = np.asarray([r["confidence"] for r in default])
    touched = np.asarray([r["source"] == "prior" and r["move"] > args.threshold for r in default])
    summary("default", default, before, np.where(touched, np.minimum(before, args.cap), before), touched)


if __name__ == "__main__":
    main()
