"""``upright export --ckpt PATH --format onnx|torchscript``: the angle path and the full model of a checkpoint.

    upright export --ckpt outputs/.../checkpoints/last.ckpt --format onnx          # → last.angle.onnx, last.full.onnx
    upright export --ckpt last.ckpt --format torchscript --out exported/ --batch 1

Two graphs: ``<stem>.angle.<ext>`` (the angle path → ``angles``, B×2 [pitch, roll] in degrees) and
``<stem>.full.<ext>`` (the full model → ``angles`` and ``lut``), each checked against the eager model after
writing (``--check``). Their inputs, the exporter and the checks: :mod:`upright.export`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

# The export library is upright.export; its names stay importable from here for callers of earlier versions.
from upright.export import (
    ANGLE_TOLERANCE_DEG,
    FORMATS,
    OPSET,
    AnglePath,
    FullModel,
    example_inputs,
    export,
    export_onnx,
    export_torchscript,
    graphs,
    has_onnxruntime,
    onnx_feeds,
    parity,
    run_exported,
)

__all__ = [
    "ANGLE_TOLERANCE_DEG",
    "FORMATS",
    "OPSET",
    "AnglePath",
    "FullModel",
    "add_arguments",
    "example_inputs",
    "export",
    "export_onnx",
    "export_torchscript",
    "graphs",
    "has_onnxruntime",
    "onnx_feeds",
    "parity",
    "run",
    "run_exported",
]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``upright export``'s options to ``parser``."""
    parser.add_argument("--ckpt", required=True, type=Path, metavar="PATH", help="checkpoint written by train.py")
    parser.add_argument("--format", choices=sorted(FORMATS), default="onnx", help="onnx (default) or torchscript")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder (default: the ckpt's)")
    parser.add_argument("--what", choices=("angle", "full", "both"), default="both", help="which graphs (both)")
    parser.add_argument("--batch", type=int, default=1, help="batch size of the example input (axis is dynamic)")
    parser.add_argument("--opset", type=int, default=OPSET, help=f"ONNX opset (default {OPSET})")
    parser.add_argument("--no-check", action="store_true", help="skip the parity check against the eager model")


def run(args: argparse.Namespace) -> int:
    """Export and print what was written and the parity errors; exit code 1 when parity fails, 2 on bad input."""
    try:
        result = export(
            args.ckpt,
            args.format,
            args.out,
            what=args.what,
            batch=args.batch,
            opset=args.opset,
            check=not args.no_check,
        )
    except (ValueError, FileNotFoundError) as error:
        print(f"upright export: {error}", file=sys.stderr)
        return 2
    except RuntimeError as error:
        print(f"upright export: {error}", file=sys.stderr)
        return 1
    code = 0
    for name, entry in result["graphs"].items():
        line = f"{name}: {entry['path']} → {', '.join(entry['outputs'])}"
        if "parity" in entry:
            line += "; max |Δ| " + ", ".join(f"{k} {v:.2e}" for k, v in entry["parity"].items())
            if entry["parity"].get("angles", 0.0) > ANGLE_TOLERANCE_DEG:
                line += f"  FAILED (angles > {ANGLE_TOLERANCE_DEG}°)"
                code = 1
        elif not args.no_check:
            line += "; parity not checked (pip install onnxruntime)"
        print(line)
    return code


def main(argv: list[str] | None = None) -> int:
    """``python -m upright.cli.export``."""
    parser = argparse.ArgumentParser(
        prog="upright export", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
