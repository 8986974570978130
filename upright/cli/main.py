"""The 'upright' console script: 'upright predict ...', 'upright export ...', 'upright benchmark ...'.

Each sub-command lives in its own module, imported only when that sub-command runs (or shows its own help):
'upright --help', 'upright --version' and usage errors answer without importing torch.

Exit codes: 0 success; 'predict' returns 1 when any input failed (see its predictions.jsonl); 2 for usage
errors (no sub-command, bad options, a missing checkpoint).
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from upright import __version__

# Sub-commands other than 'benchmark': name → (module with add_arguments(parser) and run(args), one-line help).
COMMANDS = {
    "predict": ("upright.cli.predict", "correct tilted panoramas (default: the shipped hybrid method)"),
    "export": ("upright.cli.export", "export a checkpoint's angle path and full model to ONNX or TorchScript"),
    "report": ("upright.report.cli", "paper-layout tables (Markdown, CSV, HTML) and plots of a multirun"),
    "ship-weights": ("upright.cli.ship", "turn a training checkpoint into a small weights file for the package"),
    "level": ("upright.cli.level", "read the residual tilt of upright training panoramas into a levels file"),
    "reproduce-weights": ("upright.cli.reproduce", "make the shipped model again, every training of it, into OUT"),
}
# 'upright benchmark TARGET': target → (module, one-line help).
BENCHMARKS = {
    "geometry": ("upright.benchmarks.geometry", "batched geometry against pyequilib and py360convert"),
    "synthetic": ("upright.benchmarks.synthetic", "rendering speed of the embedded synthetic panoramas"),
    "model": ("upright.benchmarks.model", "Table X: parameters, GMAC, size, latency, FPS of the presets"),
    "classical": ("upright.benchmarks.classical", "accuracy, coverage, speed of the line method and the hybrid"),
    "runtime": ("upright.benchmarks.runtime", "eager PyTorch vs ONNX Runtime, data pipeline, full-res correction"),
    "real": ("upright.benchmarks.real", "every method and inference switch on real photos, over all samples"),
    "training": ("upright.benchmarks.training", "training step time: fp32, bf16, channels_last, torch.compile"),
    "compare": ("upright.benchmarks.compare", "two rows of per-sample answers, paired, with bootstrap intervals"),
    "summary": ("upright.benchmarks.summary", "one row pooled over per-sample files (folds), with bootstrap intervals"),
    "calibrate": ("upright.benchmarks.calibrate", "fit confidence curves on the per-sample answers of runs"),
}
ROW_LEGEND = """\
Rows of 'benchmark real', 'compare' and 'summary' are METHOD[:eKrN[pM]]: e = rotation ensembling with K exact
copies (e1 = off), r = N iterative refinement steps (r0 = off), p = M copies in the refinement steps before the
last; 'network:e8r1' is the network with 8 copies and 1 refinement step (the shipped prior's switches),
'network:e8r2p4' two steps, the first with 4 copies, 'hybrid:e1r0' the hybrid over an unensembled,
unrefined network, 'vp' the line method, 'default' the shipped default (the hybrid of hybrid.yaml)."""

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")
_LITERAL = re.compile(r"``(.+?)``", re.DOTALL)


def plain(text: str | None) -> str | None:
    """Help text from a docstring: RST literals (``x``) and roles (:func:`x`) become 'x'."""
    if text is None:
        return None
    return _LITERAL.sub(r"'\1'", _ROLE.sub(r"'\1'", text))


def _plain_help(parser: argparse.ArgumentParser) -> None:
    """Every help string and description of a parser and its sub-parsers in plain text."""
    parser.description = plain(parser.description)
    parser.epilog = plain(parser.epilog)
    for action in parser._actions:
        if isinstance(action.help, str):
            action.help = plain(action.help)
        for sub in getattr(action, "choices", None) or {}:
            if isinstance(action.choices, dict) and isinstance(action.choices[sub], argparse.ArgumentParser):
                _plain_help(action.choices[sub])


def _add_command(subparsers: argparse._SubParsersAction, name: str, module: str, summary: str, load: bool) -> None:
    """A sub-command's parser; its module is imported (options, description, run) only when ``load``."""
    if not load:
        subparsers.add_parser(name, help=summary, add_help=False)
        return
    command = importlib.import_module(module)
    sub = subparsers.add_parser(
        name,
        help=summary,
        description=(command.__doc__ or summary).strip(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    command.add_arguments(sub)
    sub.set_defaults(run=command.run)


def _words(argv: list[str]) -> list[str]:
    """The positional words of a command line up to the first option (the sub-command and its target)."""
    words = []
    for arg in argv:
        if arg.startswith("-"):
            break
        words.append(arg)
    return words


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser of 'upright'; only the sub-command (and benchmark target) that ``argv`` names is imported
    (every one when ``argv`` is None)."""
    words = _words(list(argv)) if argv is not None else None
    wanted = words[0] if words else None

    def load(name: str) -> bool:
        return words is None or wanted == name

    parser = argparse.ArgumentParser(prog="upright", description="Upright panorama correction suite.")
    parser.add_argument("--version", action="version", version=f"upright {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, summary) in COMMANDS.items():
        _add_command(subparsers, name, module, summary, load(name))
    bench = subparsers.add_parser(
        "benchmark",
        help="print throughput/latency/accuracy tables for this device",
        description="Print throughput, latency and accuracy tables for this device.",
        epilog=ROW_LEGEND,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    targets = bench.add_subparsers(dest="target", metavar="TARGET")
    target = words[1] if words and wanted == "benchmark" and len(words) > 1 else None
    for name, (module, summary) in BENCHMARKS.items():
        if words is not None and target != name:
            targets.add_parser(name, help=summary, add_help=False)
            continue
        try:
            _add_command(targets, name, module, summary, True)
        except ImportError:  # an optional dependency of one benchmark is missing: the others still run
            continue
        if name in ("real", "compare", "summary"):
            targets.choices[name].epilog = ROW_LEGEND
    _plain_help(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 2
    result = args.run(args)
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())
