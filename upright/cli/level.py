"""``upright level ROOT --out FILE``: read the residual tilt of every nominally upright training panorama.

Writes a levels file (JSON, :mod:`upright.data.levels`) that ``FolderPanoramas(levels=FILE)`` — in a config,
``data.source.levels=FILE`` — uses to train on level images. A file is listed only when the line method's
readings of it, untilted and tilted, are confident and agree; the rest are listed as declined (or, with the reader's
message, unreadable) and trained on as they are. An existing output is never written over unless ``--overwrite``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from upright.data.levels import LevelSettings

    defaults = LevelSettings()
    parser.add_argument("root", help="folder(s) of upright panoramas: comma-separated, glob patterns allowed")
    parser.add_argument("--out", type=Path, required=True, help="the levels file to write (JSON)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    parser.add_argument("--height", type=int, default=defaults.height, help="ERP height the lines are read at")
    parser.add_argument("--min-confidence", type=float, default=defaults.min_confidence)
    parser.add_argument("--max-spread", type=float, default=defaults.max_spread_deg, help="degrees")
    parser.add_argument("--max-residual", type=float, default=defaults.max_residual_deg, help="degrees")
    parser.add_argument("--quiet", action="store_true", help="no line per file")


def run(args: argparse.Namespace) -> int:
    if args.out.exists() and not args.overwrite:
        print(f"upright level: {args.out} exists; pass --overwrite to replace it", file=sys.stderr)
        return 2
    from upright.data.levels import LevelSettings, estimate_levels

    def progress(key: str, level: object, problem: str | None) -> None:
        if problem is not None:  # always said: the file is trained on as it is, or fails later
            print(f"{key}: unreadable: {problem}", file=sys.stderr, flush=True)
        elif not args.quiet:
            text = "declined" if level is None else f"pitch {level.pitch:+.2f}°  roll {level.roll:+.2f}°"
            print(f"{key}: {text}", flush=True)

    settings = LevelSettings(
        height=args.height,
        min_confidence=args.min_confidence,
        max_spread_deg=args.max_spread,
        max_residual_deg=args.max_residual,
    )
    try:
        document = estimate_levels(args.root, settings, progress)
    except (FileNotFoundError, ValueError) as error:
        print(f"upright level: {error}", file=sys.stderr)
        return 2
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(document, indent=1) + "\n")
    n, d, u = len(document["levels"]), len(document["declined"]), len(document["unreadable"])
    print(f"wrote {args.out}: {n} of {n + d + u} files levelled" + (f", {u} unreadable" if u else ""))
    return 0
