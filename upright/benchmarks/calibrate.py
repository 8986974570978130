"""`upright benchmark calibrate`: fit confidence curves on the per-sample answers of several runs.

Cross-validation gives every trainable panorama an answer from a network that never saw it, one run per fold::

    upright benchmark real --root '../shared/data/real_panoramas_train*' --split fold:0/3 \\
        --ckpt fold0.pt --rows network:e8r0,default --seeds 1 --per-sample fold0.jsonl      # and folds 1, 2
    upright benchmark calibrate fold0.jsonl fold1.jsonl fold2.jsonl --out real_lite0.calibration.json

The curves (:mod:`upright.methods.calibration`) are fitted on the pooled ``default`` rows and the ``network``
rows with the default's switches (:func:`upright.methods.calibration.calibration_rows`), so the confidence of the
model trained on every panorama is read off answers that were all out of sample. A file without the raw scores
(written before they were recorded) is refused.

``--keep PATTERN`` (repeatable, shell-style, e.g. ``'network_two_view*'``) carries the matching curves of the
existing ``--out`` over unchanged and refits the rest, for curves fitted on rows of their own (the
``--ensemble 1`` two-view curves come from ``network:e1r1`` rows). Replacing ``--out`` still needs ``--force``.
"""

from __future__ import annotations

import argparse
import fnmatch
import sys
from pathlib import Path

from upright.benchmarks.compare import read_per_sample
from upright.benchmarks.real import save_calibration
from upright.methods.calibration import Calibration, calibration_from_records, calibration_rows

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("per_sample", nargs="+", type=Path, help="per-sample files of upright benchmark real")
    parser.add_argument("--out", required=True, type=Path, help="calibration JSON to write (never overwritten)")
    parser.add_argument("--force", action="store_true", help="replace --out if it exists")
    parser.add_argument(
        "--keep", action="append", default=[], metavar="PATTERN", help="carry these curves of --out over (repeatable)"
    )


def run(args: argparse.Namespace) -> int:
    keep = getattr(args, "keep", None) or []
    if args.out.exists() and not args.force:
        print(f"upright benchmark calibrate: {args.out} exists (pass --force to replace it)", file=sys.stderr)
        return 2
    kept = {}
    if keep:
        try:
            previous = Calibration.load(args.out)
        except (OSError, ValueError) as error:
            print(f"upright benchmark calibrate: --keep reads --out: {error}", file=sys.stderr)
            return 2
        kept = {name: curve for name, curve in previous.curves.items() if any(fnmatch.fnmatch(name, p) for p in keep)}
        if not kept:
            print(f"upright benchmark calibrate: {args.out}: no curve matches --keep {' '.join(keep)}", file=sys.stderr)
            return 2
    records = []
    for path in args.per_sample:
        try:
            loaded = [record for _, record in read_per_sample(path)]
        except (OSError, ValueError) as error:
            print(f"upright benchmark calibrate: {error}", file=sys.stderr)
            return 2
        rows = [r for r in loaded if r["row"] in calibration_rows()]
        if not rows:
            print(f"upright benchmark calibrate: {path}: no {' or '.join(calibration_rows())} row", file=sys.stderr)
            return 2
        if any("score" not in r for r in rows):
            print(f"upright benchmark calibrate: {path}: no raw scores (written by an older version)", file=sys.stderr)
            return 2
        records += rows
    names = ", ".join(p.name for p in args.per_sample)
    description = f"fitted by `upright benchmark calibrate` on {len(records)} answers of {names}"
    if kept:
        description += f"; {', '.join(sorted(kept))} kept from the previous file"
    calibration = calibration_from_records(records, description)
    calibration.curves.update(kept)
    save_calibration(calibration, args.out)
    return 0
