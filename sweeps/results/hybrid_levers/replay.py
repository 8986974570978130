"""Hybrid-side levers of issue 28 scored by replay: the network's out-of-fold answers are read from per-sample
records, not recomputed, and each variant of the hybrid (gates of the line evidence, the sky/ground candidate,
how a line answer and the prior are combined) settles them on the same tilted panoramas.

    python sweeps/results/hybrid_levers/replay.py --records FOLD0.jsonl[,FOLD1.jsonl,...] --folds 0[,1,2] \
        --curves 'outputs/lite0_ref/eval/prior_lofo{fold}.calibration.json' --variants base,horizon02 --out X.jsonl

Records written by `upright benchmark real --per-sample` since `--prior-records` exists hold the whole estimate
(``up``, ``sigma_deg``, the unrefined ``initial_up``) and replay exactly. Older records (the committed
``sweeps/results/levelling/fold*_levelled.jsonl``) hold only the refined angles: ``--from-angles`` rebuilds the
prior from them: the refined angles, σ from the fold's ``network`` curve at the record's score, and the
unrefined σ and confidence from its ``network_initial`` curve at ``initial_score``. That is all the default
(``first_centre: wide``) reads of a prior, so it replays exactly; ``first_initial`` cannot (the unrefined
direction is not in the record: there it gives the default's answers), and the records' own ``default`` rows are
the answers of ``first_centre: initial``, the default they were written under.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

import upright.methods.hybrid as hybrid_module
from upright.benchmarks.real import _error_deg, _tilted_sets, default_arguments, recorded_estimate
from upright.classical import with_overrides
from upright.methods import Calibration, Estimate, HybridMethod, method_config

#: name → (HybridMethod arguments, VPConfig overrides); "base" is upright/conf/method/hybrid.yaml
VARIANTS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "base": ({}, {}),
    "first_initial": ({"first_centre": "initial"}, {}),
    "first_none": ({"first_centre": "none"}, {}),
    "horizon_cov02": ({}, {"prior_min_horizon_coverage": 0.2}),
    "horizon_cov04": ({}, {"prior_min_horizon_coverage": 0.4}),
    "horizon_deg15": ({}, {"horizon_deg": 1.5}),
    "horizon_deg07": ({}, {"horizon_deg": 0.7}),
    "weak_sigmas3": ({}, {"prior_weak_sigmas": 3.0}),
    "weak_sigmas1": ({}, {"prior_weak_sigmas": 1.0}),
    "min_inliers8": ({}, {"prior_min_inliers": 8}),
    "min_spread01": ({}, {"prior_min_spread": 0.1}),
    "skyline": ({"skyline": {}}, {}),
}


def estimate_from_angles(record: dict[str, Any], calibration: Calibration, prior: dict[str, Any]) -> Estimate:
    """The prior of an older record: the refined angles, σ from the ``network`` curve at its score, the cap on
    a far refinement move (``far_move_deg`` of the shipped prior, ``prior``) where the record has
    ``refine_move_deg``; its unrefined direction, which the record lacks, is stood in for by the refined one
    with the unrefined σ and confidence (the ``network_initial`` curve at ``initial_score``)."""
    if record["pitch"] is None:
        return Estimate.declined()
    confidence, sigma = calibration("network", record["score"])
    far_move = prior.get("far_move_deg")
    if far_move is not None and record.get("refine_move_deg", 0.0) > far_move:
        confidence = min(confidence, 0.5)  # NetworkMethod's far_confidence
    estimate = Estimate.from_angles(
        record["pitch"], record["roll"], confidence=float(confidence), sigma_deg=float(sigma),
        source=record["source"],
    )  # fmt: skip
    if record.get("initial_score") is not None:
        initial_confidence, initial_sigma = calibration("network_initial", record["initial_score"])
        estimate.extra.update(
            initial_up=estimate.up.copy(), initial_confidence=initial_confidence, initial_sigma_deg=initial_sigma
        )
    return estimate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--records", required=True, help="per-sample files, one per fold (comma-separated)")
    parser.add_argument(
        "--folds", required=True, help="the fold of each records file (comma-separated; dev: the dev split)"
    )
    parser.add_argument("--curves", required=True, help="each fold's leave-one-fold-out curves ({fold} in the path)")
    parser.add_argument("--row", default="network:e8r1", help="the records' prior row")
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated names of VARIANTS")
    parser.add_argument(
        "--from-angles",
        action="store_true",
        help="rebuild the priors from the angles of records that lack up (older ones)",
    )
    parser.add_argument("--root", default="../shared/data/real_panoramas_train*")
    parser.add_argument("--dev-root", default="../shared/data/real_panoramas")
    parser.add_argument("--out", required=True, help="JSON lines: one answer per variant and sample")
    args = parser.parse_args()

    segments: dict[int, Any] = {}
    prepare = hybrid_module.prepare_segments

    def cached_prepare(image: np.ndarray, config: Any) -> Any:
        # every variant keeps the segment extraction's fields, so one extraction per image serves them all
        key = id(image)
        if key not in segments:
            segments[key] = prepare(image, config)
        return segments[key]

    hybrid_module.prepare_segments = cached_prepare
    shipped = method_config("hybrid")  # the arguments of every variant but its own, and the shipped prior's
    base = {k: v for k, v in shipped.items() if k not in ("_target_", "prior", "vp")}
    shipped_prior = shipped["prior"]
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    lines = []
    for path, fold in zip(args.records.split(","), args.folds.split(","), strict=True):
        calibration = Calibration.load(args.curves.format(fold=fold))
        records = {}
        for line in Path(path).read_text().splitlines():
            r = json.loads(line)
            if r["row"] == args.row:
                records[(r["name"], int(r["range"]), int(r["seed"]))] = r
        bench = default_arguments()
        if fold == "dev":  # the final report, looked at once: the dev split's 3 seeded tilts per range
            bench.root, bench.split, bench.seeds = args.dev_root, "dev", 3
        else:
            bench.root, bench.split, bench.seeds = args.root, f"fold:{fold}/3", 1
        samples, _ = _tilted_sets(bench)
        print(f"fold {fold}: {len(samples)} samples", flush=True)
        for name in variants:
            method_args, vp = VARIANTS[name]
            method = HybridMethod(
                prior=None, vp=with_overrides(None, **vp), calibration=calibration, **{**base, **method_args}
            )
            start = time.perf_counter()
            for s in samples:
                record = records[(s["name"], s["range"], s["seed"])]
                prior = (
                    estimate_from_angles(record, calibration, shipped_prior)
                    if args.from_angles
                    else recorded_estimate(record)
                )
                estimate, _ = method.answer(s["image"], prior)
                lines.append(
                    {
                        "variant": name, "fold": fold if fold == "dev" else int(fold), "name": s["name"],
                        "kind": s["kind"], "range": s["range"],
                        "seed": s["seed"], "gt_pitch": s["gt"][0], "gt_roll": s["gt"][1],
                        "pitch": estimate.pitch, "roll": estimate.roll, "source": estimate.source,
                        "confidence": float(estimate.confidence),
                        "error_deg": _error_deg(estimate.up, s) if estimate.answered else 180.0,
                        "up": [float(v) for v in estimate.up] if estimate.answered else None,
                        "prior_up": [float(v) for v in prior.up] if prior.answered else None,
                        "prior_sigma_deg": float(prior.sigma_deg), "score": estimate.extra.get("score"),
                    }
                )  # fmt: skip
            errors = np.array([x["error_deg"] for x in lines if x["variant"] == name and str(x["fold"]) == fold])
            print(
                f"  {name:18s} acc@2 {np.mean(errors <= 2):.3f} acc@5 {np.mean(errors <= 5):.3f} "
                f"({time.perf_counter() - start:.0f} s)",
                flush=True,
            )
        segments.clear()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("".join(json.dumps(x) + "\n" for x in lines))
    print(f"saved {args.out} ({len(lines)} answers)")


if __name__ == "__main__":
    main()
