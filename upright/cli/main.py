"""The ``upright`` console script: ``upright predict …``, ``upright export …``, ``upright benchmark …``.

Exit codes: 0 success; ``predict`` returns 1 when any input failed (see its predictions.jsonl); 2 for usage
errors (no sub-command, bad options, a missing checkpoint).
"""

from __future__ import annotations

import argparse
import importlib
import sys

BENCHMARKS = {
    "geometry": "upright.benchmarks.geometry",
    "synthetic": "upright.benchmarks.synthetic",
    "model": "upright.benchmarks.model",
    "classical": "upright.benchmarks.classical",
    "runtime": "upright.benchmarks.runtime",
    "real": "upright.benchmarks.real",
    "training": "upright.benchmarks.training",
    "compare": "upright.benchmarks.compare",
    "calibrate": "upright.benchmarks.calibrate",
}
# Sub-commands other than ``benchmark``: name → module with ``add_arguments(parser)`` and ``run(args)``.
COMMANDS = {
    "predict": "upright.cli.predict",
    "export": "upright.cli.export",
    "report": "upright.report.cli",
    "ship-weights": "upright.cli.ship",
    "reproduce-weights": "upright.cli.reproduce",
}


def _command_parsers(subparsers: argparse._SubParsersAction) -> None:
    for name, module in COMMANDS.items():
        command = importlib.import_module(module)
        doc = (command.__doc__ or "").strip()
        sub = subparsers.add_parser(
            name,
            help=doc.splitlines()[0] if doc else None,
            description=doc,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        command.add_arguments(sub)
        sub.set_defaults(run=command.run)


def _benchmark_parser(subparsers: argparse._SubParsersAction) -> None:
    bench = subparsers.add_parser("benchmark", help="print throughput/latency tables for this device")
    targets = bench.add_subparsers(dest="target", metavar="TARGET")
    for name, module in BENCHMARKS.items():
        try:
            target = importlib.import_module(module)
        except ImportError:
            continue
        sub = targets.add_parser(name, help=(target.__doc__ or "").strip().splitlines()[0])
        target.add_arguments(sub)
        sub.set_defaults(run=target.run)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="upright", description="Upright panorama correction suite.")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    _command_parsers(subparsers)
    _benchmark_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 2
    result = args.run(args)
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())
