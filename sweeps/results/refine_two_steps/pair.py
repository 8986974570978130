"""Two sets of default answers on the same tilted panoramas, paired: per range and pooled, acc@2 / acc@5 of each, the
difference with a 95 % bootstrap interval over panoramas (`upright.benchmarks.compare.paired_difference`), wins and
losses at 5°, answers more than 12° off at confidence ≥ 0.7, and the Brier score of the confidence as P(error ≤ 5°).

    python sweeps/results/refine_two_steps/pair.py A.jsonl B.jsonl [--group outdoor]

Each file holds replayed answers (`variant` base, `../hybrid_levers/replay.py`) or benchmark records (row `default`).
"""

import argparse
import json

import numpy as np

from upright.benchmarks.compare import paired_difference


def answers(path: str) -> dict[tuple, dict]:
    keep = {}
    for record in map(json.loads, open(path)):
        if record.get("variant", "base") == "base" and record.get("row", "default") == "default":
            keep[(record.get("fold", 0), record["name"], int(record["range"]), int(record["seed"]))] = record
    return keep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--group", default="all", choices=("all", "indoor", "outdoor"))
    args = parser.parse_args()
    a, b = answers(args.a), answers(args.b)
    if set(a) != set(b):
        raise SystemExit(f"the two files hold different samples ({len(a)} and {len(b)}, {len(set(a) ^ set(b))} apart)")
    print(f"A = {args.a}\nB = {args.b}\ngroup {args.group}")
    for label, ranges in (("±30", {30}), ("±60", {60}), ("pooled", {30, 60})):
        keys = sorted(k for k in a if k[2] in ranges and args.group in ("all", a[k]["kind"]))
        ea, eb = (np.array([side[k]["error_deg"] for k in keys]) for side in (a, b))
        ca, cb = (np.array([side[k]["confidence"] for k in keys]) for side in (a, b))
        names = np.array([k[1] for k in keys])
        line = f"{label:6s} n={len(keys):3d}"
        for limit in (2.0, 5.0):
            d = paired_difference(ea, eb, names, limit)
            line += f"  acc@{limit:.0f} {np.mean(ea <= limit):.3f} -> {np.mean(eb <= limit):.3f} "
            line += f"{d.delta:+.3f} [{d.low:+.3f}, {d.high:+.3f}]"
        wins, losses = int(np.sum((eb <= 5) & (ea > 5))), int(np.sum((ea <= 5) & (eb > 5)))
        gross = [int(np.sum((e > 12) & (c >= 0.7))) for e, c in ((ea, ca), (eb, cb))]
        brier = [float(np.mean((c - (e <= 5)) ** 2)) for e, c in ((ea, ca), (eb, cb))]
        line += f"  median {np.median(ea):.2f} -> {np.median(eb):.2f}  wins/losses@5 {wins}/{losses}"
        line += f"  gross {gross[0]} -> {gross[1]}  Brier {brier[0]:.4f} -> {brier[1]:.4f}"
        print(line)


if __name__ == "__main__":
    main()
