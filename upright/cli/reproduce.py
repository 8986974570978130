"""``upright reproduce-weights OUT``: make the shipped model again, every training of it in order, into OUT.

Runs the trainings of :data:`upright.weights.SHIPPED_CHAIN` one after the other (``python train.py
experiment=<stage>``, each stage started from the weights the one before it wrote into OUT, not from the
package's), keeps each run under ``OUT/runs/<stage>/``, ships its final weights as ``OUT/<stage>.pt`` and then
fits the confidence curves of the pair on the real dev split (``upright benchmark real --fit-calibration``,
twice: the network's curve sets the hybrid's σ, which the second fit sees) into
``OUT/<first stage>.calibration.json``, where :class:`~upright.methods.network.NetworkMethod` finds them beside
the weights. Use the result with ``upright predict IN --out DIR --ckpt OUT/real_cpu.pt --refiner
OUT/<last stage>.pt``, or copy OUT's ``.pt`` and ``.calibration.json`` files into ``upright/weights/`` to
replace the shipped ones.

Extra ``key=value`` arguments go to every training (e.g. ``trainer=gpu``, ``data.source.real_train=…``);
``--stage STAGE:key=value`` to one of them (e.g. ``--stage real_cpu:trainer.max_steps=4800``). A
stage whose ``OUT/<stage>.pt`` exists is not trained again, so an interrupted chain goes on where it stopped; a
stage interrupted mid-training resumes from its run's ``last.ckpt`` (the interrupted run is kept, renamed
``OUT/runs/<stage>.interrupted``). No stage's run or weights are written over (nor a calibration file already
there). Needs the repository checkout (``train.py`` and ``conf/``).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

DEFAULT_DEV_ROOT = "../shared/data/real_panoramas"  # relative to the checkout, like data=real_mix's folders


@dataclass(frozen=True)
class Stage:
    """One training of the chain: its experiment, its command, its run folder and the weights it ships."""

    experiment: str
    command: list[str]
    run_dir: Path
    weights: Path


def plan(
    out: Path,
    overrides: list[str],
    root: Path,
    python: str = sys.executable,
    stage_overrides: dict[str, list[str]] | None = None,
) -> list[Stage]:
    """The trainings that make the shipped weights into ``out``, in order (nothing is run).

    ``overrides`` go to every training, ``stage_overrides[experiment]`` after them to that stage's only.
    """
    from upright.weights import SHIPPED_CHAIN

    stage_overrides = stage_overrides or {}
    if unknown := sorted(set(stage_overrides) - {experiment for experiment, _ in SHIPPED_CHAIN}):
        chain = ", ".join(experiment for experiment, _ in SHIPPED_CHAIN)
        raise ValueError(f"--stage: {', '.join(unknown)} is not a stage of the chain ({chain})")
    stages = []
    for experiment, start in SHIPPED_CHAIN:
        run_dir = out / "runs" / experiment
        command = [python, str(root / "train.py"), f"experiment={experiment}"]
        if start is not None:
            command.append(f"init_weights={(out / f'{start}.pt').resolve()}")
        command += [f"hydra.run.dir={run_dir.resolve()}", *overrides, *stage_overrides.get(experiment, [])]
        stages.append(Stage(experiment, command, run_dir, out / f"{experiment}.pt"))
    return stages


def parse_stage_overrides(values: list[str]) -> dict[str, list[str]]:
    """``["real_cpu:trainer.max_steps=4800", …]`` → ``{"real_cpu": ["trainer.max_steps=4800"], …}``."""
    parsed: dict[str, list[str]] = {}
    for value in values:
        stage, _, override = value.partition(":")
        if not stage or "=" not in override:
            raise ValueError(f"--stage takes STAGE:key=value, got {value!r}")
        parsed.setdefault(stage, []).append(override)
    return parsed


def calibration_arguments(out: Path, dev_root: str) -> argparse.Namespace:
    """The ``upright benchmark real`` arguments that fit the chain's confidence curves into ``out``."""
    from upright.benchmarks.real import default_arguments
    from upright.weights import SHIPPED_CHAIN, calibration_beside

    first, last = SHIPPED_CHAIN[0][0], SHIPPED_CHAIN[-1][0]
    args = default_arguments()
    args.root = dev_root
    args.ckpt = str(out / f"{first}.pt")
    args.refiner = str(out / f"{last}.pt")
    args.rows = "network:e8r1,default"
    args.fit_calibration = str(calibration_beside(out / f"{first}.pt"))
    return args


def find_root(given: Path | None) -> Path:
    """The repository checkout holding ``train.py`` and ``conf/``: ``given``, the working directory or the
    checkout the package is installed from (editable install); ValueError when there is none."""
    candidates = [given] if given is not None else [Path.cwd(), Path(__file__).resolve().parents[2]]
    for root in candidates:
        if (root / "train.py").is_file() and (root / "conf" / "train.yaml").is_file():
            return root.resolve()
    raise ValueError(
        f"no repository checkout (train.py and conf/train.yaml) in {', '.join(map(str, candidates))}: run it from "
        "the checkout's root or pass --root"
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("out", type=Path, help="output folder (created; the stages' runs and weights go here)")
    parser.add_argument("overrides", nargs="*", help="key=value overrides for every training (e.g. trainer=gpu)")
    parser.add_argument("--root", type=Path, default=None, help="repository checkout (default: found)")
    parser.add_argument(
        "--dev-root",
        default=None,
        help="real panoramas with a SPLITS.md 'dev' section to fit the confidence curves on (default: "
        f"{DEFAULT_DEV_ROOT} beside the checkout)",
    )
    parser.add_argument(
        "--stage",
        action="append",
        default=[],
        metavar="STAGE:KEY=VALUE",
        help="an override for one stage only, after the common ones (repeatable; e.g. real_cpu:trainer.max_steps=4800)",
    )
    parser.add_argument("--no-calibration", action="store_true", help="train and ship only; fit no confidence curves")
    parser.add_argument("--dry-run", action="store_true", help="print the commands and stop")


def _free_name(path: Path) -> Path:
    """``path``, or ``path-2``, ``path-3``, … : the first that does not exist."""
    candidate, k = path, 1
    while candidate.exists():
        k += 1
        candidate = path.with_name(f"{path.name}-{k}")
    return candidate


def _error(message: str) -> int:
    print(f"upright reproduce-weights: {message}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from upright.weights import calibration_beside, strip_checkpoint

    bad = [o for o in args.overrides if "=" not in o]
    if bad:
        return _error(f"overrides are key=value: {', '.join(bad)}")
    try:
        root = find_root(args.root)
    except ValueError as error:
        return _error(str(error))
    out = args.out.expanduser()
    if out.exists() and not out.is_dir():
        return _error(f"{out} exists and is not a folder")
    try:
        stages = plan(out, args.overrides, root, stage_overrides=parse_stage_overrides(args.stage))
    except ValueError as error:
        return _error(str(error))
    for stage in stages:
        print(("done: " if stage.weights.is_file() else "") + " ".join(stage.command), flush=True)
    if args.dry_run:
        return 0
    out.mkdir(parents=True, exist_ok=True)
    for stage in stages:
        if stage.weights.is_file():
            continue
        command = stage.command
        if stage.run_dir.exists():
            interrupted = stage.run_dir / "checkpoints" / "last.ckpt"
            if not interrupted.is_file():
                return _error(
                    f"{stage.run_dir} exists but {stage.weights} and {interrupted} do not (an interrupted training "
                    "before its first checkpoint?): move it away to train that stage again"
                )
            kept = _free_name(stage.run_dir.with_name(f"{stage.experiment}.interrupted"))
            stage.run_dir.rename(kept)  # kept whole; the resumed run gets a fresh folder
            resume_from = kept / interrupted.relative_to(stage.run_dir)
            command = [*command, f"ckpt_path={resume_from.resolve()}"]
            print(f"resuming {stage.experiment} from {resume_from}", flush=True)
        result = subprocess.run(command, cwd=root)
        if result.returncode != 0:
            return _error(f"training {stage.experiment} failed (exit {result.returncode}); its run: {stage.run_dir}")
        checkpoint = stage.run_dir / "checkpoints" / "last.ckpt"
        if not checkpoint.is_file():
            return _error(f"training {stage.experiment} wrote no {checkpoint}")
        path = strip_checkpoint(checkpoint, stage.weights)
        print(f"wrote {path} ({path.stat().st_size / 2**20:.1f} MiB)", flush=True)
    calibration = calibration_beside(stages[0].weights)
    dev_root = Path(args.dev_root).expanduser() if args.dev_root else root / DEFAULT_DEV_ROOT
    if args.no_calibration or calibration.is_file():
        print("confidence curves: " + ("not fitted (--no-calibration)" if args.no_calibration else f"{calibration}"))
    elif not (dev_root / "SPLITS.md").is_file():
        print(f"confidence curves: not fitted ({dev_root}/SPLITS.md not found; pass --dev-root)")
    else:
        from upright.benchmarks.real import run as benchmark

        for _ in range(2):  # the network's curve sets the hybrid's σ, which the second fit sees
            benchmark(calibration_arguments(out, str(dev_root)))
    last = stages[-1].weights
    print(f"use: upright predict IN --out DIR --ckpt {stages[0].weights} --refiner {last}")
    return 0
