"""`upright benchmark classical`: accuracy, coverage and speed of the line-based baseline (upright.classical).

Real photos: the ``--split`` (default ``dev``) of ``--root`` (``SPLITS.md`` there), each tilted once per range
±K (K in ``--ranges``) by ``TiltSampler(K, K, seed=--seed)``; indoor/outdoor from the in/out column of
``SOURCES.md``. Synthetic: ``--synthetic-count`` scenes per kind (indoor, outdoor, sparse). Reported per
group and range: coverage (fraction answered) and, over the answered samples, acc@1/2/5/12 and the median of
``paper_angle_error`` and ``up_vector_error`` (docs/conventions.md §6). The hybrid is the shipped one
(:class:`upright.methods.HybridMethod` with the settings of ``upright/conf/method/hybrid.yaml``, through its
functional form :func:`upright.methods.refine_with_prior`), its network prior replaced by truth +
N(0, ``--prior-noise``°) per angle with expected error ``--prior-sigma`` and confidence ``--prior-confidence``
(the zenith rule acts only on a prior under 0.5); it is scored against that prior. Seconds per panorama are measured at
``--height``×2·``--height`` on one thread (``torch.set_num_threads(1)``, ``cv2.setNumThreads(1)``).

Only the split named is loaded; use ``dev`` while developing (never tune on a holdout split).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from upright.benchmarks.common import print_table, save_json
from upright.classical import VPConfig, estimate_up
from upright.data import TiltSampler, load_panorama
from upright.data.datasets import read_split
from upright.geometry import tilt
from upright.methods import method_config, refine_with_prior
from upright.metrics.functional import paper_angle_error, threshold_accuracy, up_vector_error
from upright.synthetic import render

THRESHOLDS = (1, 2, 5, 12)
SYNTHETIC_KINDS = ("indoor", "outdoor", "sparse")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--root", default="../shared/data/real_panoramas", help="folder of real upright panoramas")
    parser.add_argument("--split", default="dev", help="section of <root>/SPLITS.md to evaluate")
    parser.add_argument("--ranges", default="30,60,90", help="comma-separated tilt half-ranges, degrees")
    parser.add_argument("--height", type=int, default=512, help="ERP height the panoramas are loaded at")
    parser.add_argument("--synthetic-count", type=int, default=10, help="synthetic scenes per kind (0: skip)")
    parser.add_argument("--prior-noise", type=float, default=3.0, help="hybrid prior noise σ, degrees")
    parser.add_argument("--prior-sigma", type=float, default=5.0, help="hybrid: the prior's expected error, degrees")
    parser.add_argument(
        "--prior-confidence", type=float, default=1.0, help="hybrid: the prior's confidence (under 0.5: zenith rule)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the tilts and the prior noise")
    parser.add_argument("--json", default=None, help="also save the numbers here")


def default_arguments() -> argparse.Namespace:
    """The arguments of `upright benchmark classical` with every default (to set some and call :func:`run`)."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args([])


def hybrid_options() -> dict[str, Any]:
    """The shipped hybrid's settings (``upright/conf/method/hybrid.yaml`` without its network prior), as
    :func:`upright.methods.refine_with_prior` takes them."""
    options = {k: v for k, v in method_config("hybrid").items() if k not in ("_target_", "prior")}
    options["config"] = VPConfig(**dict(options.pop("vp", None) or {}))
    return options


def indoor_outdoor(sources: Path) -> dict[str, str]:
    """``{stem: "indoor" | "outdoor"}`` from the markdown table of SOURCES.md (its ``in/out`` column)."""
    table: dict[str, str] = {}
    column = None
    for line in sources.read_text().splitlines():
        if not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if "in/out" in cells:
            column = cells.index("in/out")
        elif column is not None and len(cells) > column and cells[column] in ("indoor", "outdoor"):
            table[Path(cells[0]).stem] = cells[column]
    return table


def _tilted(image: np.ndarray, pitch: float, roll: float) -> torch.Tensor:
    upright = torch.from_numpy(image).permute(2, 0, 1)[None].float() / 255.0  # 1×3×H×W
    return tilt(upright, pitch, roll)[0]  # 3×H×W


def _score(samples: list[dict[str, Any]], key: str) -> dict[str, float]:
    """Coverage and the §6 metrics over the answered samples of one method (`key` holds pred or None)."""
    answered = [s for s in samples if s[key] is not None]
    out: dict[str, float] = {"n": float(len(samples)), "coverage": len(answered) / max(1, len(samples))}
    if not answered:
        return out
    pred = torch.tensor([s[key] for s in answered], dtype=torch.float64)
    gt = torch.tensor([s["gt"] for s in answered], dtype=torch.float64)
    angle, up = paper_angle_error(pred, gt), up_vector_error(pred, gt)
    for k, acc in zip(THRESHOLDS, threshold_accuracy(angle, THRESHOLDS).tolist(), strict=True):
        out[f"angle/acc@{k}"] = acc
    out["angle/median"] = float(np.median(angle.numpy()))
    out["up/median"] = float(np.median(up.numpy()))
    return out


def _evaluate(
    image: np.ndarray,
    gt: tuple[float, float],
    rng: np.random.Generator,
    args: argparse.Namespace,
    hybrid_settings: dict[str, Any],
) -> dict:
    tilted = _tilted(image, *gt)
    t0 = time.perf_counter()
    result = estimate_up(tilted, config=VPConfig())
    seconds = time.perf_counter() - t0
    prior = (gt[0] + rng.normal(0.0, args.prior_noise), gt[1] + rng.normal(0.0, args.prior_noise))
    hybrid = refine_with_prior(
        tilted, *prior, prior_sigma_deg=args.prior_sigma, prior_confidence=args.prior_confidence, **hybrid_settings
    )
    return {
        "gt": gt,
        "vp": None if result is None else (result.pitch, result.roll),
        "prior": prior,
        "hybrid": (hybrid.pitch, hybrid.roll),
        "fallback": hybrid.fallback,
        "seconds": seconds,
    }


def _rows(groups: dict[tuple[str, int], list[dict]]) -> tuple[list[list[object]], dict[str, dict]]:
    rows, numbers = [], {}
    for (group, k), samples in groups.items():
        vp, prior, hybrid = _score(samples, "vp"), _score(samples, "prior"), _score(samples, "hybrid")
        numbers[f"{group}@±{k}"] = {"vp": vp, "prior": prior, "hybrid": hybrid}
        accs = [vp.get(f"angle/acc@{t}", float("nan")) for t in THRESHOLDS]
        rows.append(
            [group, f"±{k}", len(samples), vp["coverage"], *accs, vp.get("angle/median", float("nan"))]
            + [vp.get("up/median", float("nan")), prior["up/median"], hybrid["up/median"]]
        )
    return rows, numbers


HEADERS = ["group", "range", "n", "answered", *(f"acc@{k}" for k in THRESHOLDS), "med angle", "med up"]
HEADERS += ["prior med up", "hybrid med up"]


def run(args: argparse.Namespace | None = None) -> dict:
    """Score the classical baseline; print the tables; return ``{"real": ..., "synthetic": ..., "seconds": ...}``.

    Keys of the groups are ``"<group>@±<K>"`` with ``{"vp": metrics, "prior": metrics, "hybrid": metrics}``,
    metrics as :func:`_score` (coverage, ``angle/acc@K``, ``angle/median``, ``up/median``).
    """
    args = args or default_arguments()
    hybrid_settings = hybrid_options()
    ranges = [int(float(k)) for k in str(args.ranges).split(",") if k.strip()]
    threads = torch.get_num_threads(), cv2.getNumThreads()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)
    result: dict[str, Any] = {"height": args.height, "split": args.split, "ranges": ranges}
    seconds: list[float] = []
    try:
        root = Path(args.root).expanduser()
        split_file = root / "SPLITS.md"
        if root.is_dir() and split_file.is_file():
            names = read_split(split_file, args.split)
            kinds = indoor_outdoor(root / "SOURCES.md") if (root / "SOURCES.md").is_file() else {}
            groups: dict[tuple[str, int], list[dict]] = {}
            for k in ranges:
                sampler = TiltSampler(float(k), float(k), seed=args.seed)
                for index, name in enumerate(names):
                    files = sorted(root.glob(f"{name}.*"))
                    if not files:
                        raise FileNotFoundError(f"{root}: split '{args.split}' names {name}, no such file")
                    sample = _evaluate(load_panorama(files[0], args.height), sampler(index), rng, args, hybrid_settings)
                    seconds.append(sample["seconds"])
                    for group in ("all", kinds.get(name, "unknown")):
                        groups.setdefault((group, k), []).append(sample)
            rows, result["real"] = _rows(groups)
            print_table(HEADERS, rows, title=f"classical (vp) on real photos, split '{args.split}' of {root}")
        else:
            print(f"benchmark classical: {root} (with SPLITS.md) not found; skipping the real-photo part")
        if args.synthetic_count > 0:
            groups = {}
            for k in ranges:
                sampler = TiltSampler(float(k), float(k), seed=args.seed + 1)
                for kind in SYNTHETIC_KINDS:
                    for index in range(args.synthetic_count):
                        image = render(index, seed=args.seed, height=args.height, kind=kind)
                        sample = _evaluate(image, sampler(index), rng, args, hybrid_settings)
                        seconds.append(sample["seconds"])
                        groups.setdefault((kind, k), []).append(sample)
            rows, result["synthetic"] = _rows(groups)
            print_table(HEADERS, rows, title=f"classical (vp) on synthetic scenes ({args.synthetic_count} per kind)")
    finally:
        torch.set_num_threads(threads[0])
        cv2.setNumThreads(threads[1])
    if seconds:
        result["seconds"] = {"median": statistics.median(seconds), "max": max(seconds), "count": len(seconds)}
        print(
            f"estimate_up: {statistics.median(seconds):.3f} s per {args.height}×{2 * args.height} panorama "
            f"(median of {len(seconds)}, max {max(seconds):.3f} s; 1 thread)"
        )
    save_json(args.json, result)
    return result


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    main()
