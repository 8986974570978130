"""``upright ship-weights CKPT``: turn a training checkpoint into a small weights file for the package.

Keeps only the network's fp32 state dict and its plain-data hyper-parameters (no optimiser state, no pickled
code: it loads with ``torch.load(weights_only=True)``). The default output is the shipped prior's file,
``upright/weights/real_lite0.pt``; the file is never written over unless ``--force``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("checkpoint", type=Path, help="a checkpoint written by train.py (e.g. last.ckpt)")
    parser.add_argument("--out", type=Path, default=None, help="output file (default: the shipped weights file)")
    parser.add_argument("--force", action="store_true", help="replace an existing output file")


def run(args: argparse.Namespace) -> int:
    from upright.weights import SHIPPED, strip_checkpoint

    out = args.out or Path(__file__).resolve().parents[1] / "weights" / f"{SHIPPED}.pt"
    if not args.checkpoint.is_file():
        print(f"upright ship-weights: {args.checkpoint}: no such checkpoint file", file=sys.stderr)
        return 2
    if out.exists() and not args.force:
        print(f"upright ship-weights: {out} exists; pass --force to replace it", file=sys.stderr)
        return 2
    try:
        path = strip_checkpoint(args.checkpoint, out)
    except (ValueError, KeyError) as error:
        print(f"upright ship-weights: {error}", file=sys.stderr)
        return 2
    print(f"wrote {path} ({path.stat().st_size / 2**20:.1f} MiB)")
    return 0
