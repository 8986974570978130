"""`upright benchmark real`: every method and inference switch on real photos, over ALL samples.

The ``--split`` (default ``dev``) of ``--root`` (its ``SPLITS.md``, every image of the folder with ``--split all``,
or the held-out fold of a cross-validation with ``--split fold:K/N``; several folders comma-separated;
indoor/outdoor from the ``in/out`` column of ``SOURCES.md``) is tilted ``--seeds`` times per range ±K (K in
``--ranges``; tilt of image i, seed s: ``TiltSampler(K, K, seed=s)(i)``, uniform per angle), at
``--height``×2·``--height``, and each row of ``--rows`` estimates the up vector of every tilted panorama exactly as
``upright predict`` would (the same :mod:`upright.methods`). Reported per row, range and group (all / indoor /
outdoor): coverage, acc@2 and acc@5 of the geodesic up-vector error over ALL samples (a declined sample is a miss),
the median error, and seconds per panorama; per row, a reliability table (:func:`reliability`: for each confidence
bin, how often its answers were within 2° and 5°), which checks the confidence curves on data they were not fitted
on. Rows (``name:options``): ``network`` (``e`` ensemble copies, ``r`` refinement steps, e.g. ``network:e8r1``;
``p`` copies in the refinement steps before the last, e.g. ``network:e8r2p4``),
``vp``, ``hybrid:e8r1``; ``default`` is the shipped default (``hybrid`` of ``upright/conf/method/hybrid.yaml``).

``--readout`` picks where a network row reads its up vector (``auto``: the up-field head when the network has
one, else the angle head), ``--refiner`` the network of its refinement steps (``self``, or a file; default: the
shipped refiner with the shipped weights). ``--fit-calibration PATH`` fits the confidence curves
(:mod:`upright.methods.calibration`) on the samples of the ``network`` row with the default switches and of the
default row, and writes them to PATH (``<stem>.calibration.json`` beside the ``--ckpt`` file is where a network
finds them); the table of the curves is printed. ``--per-sample PATH`` writes every row's answer for every
sample (JSON lines), which ``upright benchmark compare`` pairs between two rows or two runs with bootstrap
intervals over panoramas (:mod:`upright.benchmarks.compare`); its records of a network row hold the whole
estimate, and ``--prior-records PATH`` replays the hybrid rows on them (the prior of ``--prior-row``) instead of
running the network. Only the split named is loaded: use ``dev`` (never tune on a holdout split).
"""

from __future__ import annotations

import argparse
import json
import re
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import torch

from upright.benchmarks.classical import indoor_outdoor
from upright.benchmarks.common import print_table, save_json
from upright.data import TiltSampler, load_panorama
from upright.data.datasets import read_split
from upright.data.io import cross_validation_files, expand_roots, find_images
from upright.geometry import tilt, up_vector
from upright.methods import Calibration, HybridMethod, build_method, method_config
from upright.methods.calibration import calibration_from_records
from upright.methods.names import READOUTS

DEFAULT_ROWS = "network:e1r0,network:e8r0,network:e1r1,network:e8r1,vp,hybrid:e1r0,default"
CONFIDENCE_BINS = (0.0, 0.5, 0.7, 0.8, 0.9, 1.0)


def reliability(
    confidence: np.ndarray, errors: np.ndarray, edges: tuple[float, ...] = CONFIDENCE_BINS
) -> list[dict[str, float | int | None]]:
    """How often the answers of each confidence bin were right, to check a calibration on other data.

    Bin k holds the answers with ``edges[k] <= confidence < edges[k + 1]`` (the last bin is closed). Per bin:
    ``low``, ``high``, ``n``, the mean ``confidence`` and the ``acc@2`` / ``acc@5`` of its errors (degrees; a
    declined answer counts as a miss); the three are None for an empty bin. Confidence is P(error ≤ 5°), so a
    calibrated method has ``acc@5`` close to ``confidence`` in every bin.
    """
    confidence, errors = np.asarray(confidence, dtype=float), np.asarray(errors, dtype=float)
    if confidence.shape != errors.shape:
        raise ValueError(f"confidence {confidence.shape} and errors {errors.shape} differ in shape")
    bins = []
    for k, (low, high) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        last = k == len(edges) - 2
        inside = (confidence >= low) & ((confidence <= high) if last else (confidence < high))
        e = errors[inside]
        bins.append(
            {
                "low": float(low),
                "high": float(high),
                "n": int(inside.sum()),
                "confidence": float(confidence[inside].mean()) if e.size else None,
                "acc@2": float((e <= 2).mean()) if e.size else None,
                "acc@5": float((e <= 5).mean()) if e.size else None,
            }
        )
    return bins


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--root", default="../shared/data/real_panoramas", help="folder(s) of real upright panoramas, comma-separated"
    )
    parser.add_argument(
        "--split",
        default="dev",
        help="section of <root>/SPLITS.md to evaluate; all = every image; fold:K/N = held-out fold K of N",
    )
    parser.add_argument("--ranges", default="30,60", help="comma-separated tilt half-ranges, degrees")
    parser.add_argument("--seeds", type=int, default=3, help="tilts per panorama and range (seeds 0..N-1)")
    parser.add_argument("--height", type=int, default=512, help="ERP height the panoramas are loaded at")
    parser.add_argument(
        "--ckpt", default=None, help="network checkpoint (default: shipped weights); curves: <stem>.calibration.json"
    )
    parser.add_argument("--rows", default=DEFAULT_ROWS, help=f"methods to score (default {DEFAULT_ROWS})")
    parser.add_argument("--readout", default=None, choices=READOUTS, help="network readout (default auto)")
    parser.add_argument(
        "--refiner", default=None, help="network of the refinement steps: self or a file (default auto)"
    )
    parser.add_argument("--fit-calibration", default=None, metavar="PATH", help="fit confidence curves, save here")
    parser.add_argument("--json", default=None, help="also save the numbers here")
    parser.add_argument(
        "--per-sample",
        default=None,
        metavar="PATH",
        help="also write every row's answer for every sample here (JSON lines; upright benchmark compare reads them)",
    )
    parser.add_argument(
        "--prior-records",
        default=None,
        metavar="PATH",
        help="replay: the hybrid rows take their prior from these --per-sample records (row --prior-row) instead of "
        "running the network, so a hybrid-side change is scored on stored network answers",
    )
    parser.add_argument("--prior-row", default="network:e8r1", help="the row of --prior-records that is the prior")


def default_arguments() -> argparse.Namespace:
    """The arguments of `upright benchmark real` with every default (to set some and call :func:`run`)."""
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return parser.parse_args([])


def row_switches(spec: str) -> tuple[str, dict[str, int]]:
    """The method name and network switches of a row spec: ``network:e8r2p4`` →
    ``("network", {"ensemble": 8, "refine_steps": 2, "early_ensemble": 4})``; ``default`` → ``("hybrid", {})``."""
    name, _, options = spec.partition(":")
    if name == "default":
        return "hybrid", {}
    match = re.fullmatch(r"(?:e(\d+))?(?:r(\d+))?(?:p(\d+))?", options)
    if match is None:
        raise ValueError(f"row {spec!r}: options are e<copies>r<steps>[p<copies>], e.g. network:e8r1, network:e8r2p4")
    keys = ("ensemble", "refine_steps", "early_ensemble")
    return name, {key: int(value) for key, value in zip(keys, match.groups(), strict=True) if value}


def build_row(spec: str, ckpt: str | None, readout: str | None = None, refiner: str | None = None) -> Any:
    """The method of a row spec (``network:e8r1``, ``vp``, ``hybrid:e1r0``, ``default``; :func:`row_switches`);
    ``readout`` and ``refiner``: where a network row's up vector is read and which network refines it
    (:class:`~upright.methods.network.NetworkMethod`)."""
    name, switches = row_switches(spec)
    config = method_config(name)
    if name == "vp":
        return build_method(config)
    return build_method(config, checkpoint=ckpt, readout=readout, refiner=refiner, **switches)


def _split_files(root: Path, split: str) -> list[Path]:
    """The files of one split of ``root`` (its ``SPLITS.md``), every image in it for ``split="all"``, or the
    held-out fold K of N for ``split="fold:K/N"`` (what ``data.source.cv_folds=N data.source.cv_fold=K`` left
    out of training)."""
    if split == "all":
        return find_images(root)
    fold = re.fullmatch(r"fold:(\d+)/(\d+)", split)
    if fold is not None:
        return cross_validation_files(find_images(root), int(fold.group(2)), int(fold.group(1)), keep="held_out")
    files = []
    for name in read_split(root / "SPLITS.md", split):
        found = sorted(root.glob(f"{name}.*"))
        if not found:
            raise FileNotFoundError(f"{root}: split '{split}' names {name}, no such file")
        files.append(found[0])
    return files


def _tilted_sets(args: argparse.Namespace) -> tuple[list[dict[str, Any]], list[str]]:
    files, kinds = [], {}
    for root in expand_roots(args.root):
        files += _split_files(root, args.split)
        kinds.update(indoor_outdoor(root / "SOURCES.md") if (root / "SOURCES.md").is_file() else {})
    names = [f.stem for f in files]
    images = []
    for path in files:
        images.append(torch.from_numpy(load_panorama(path, args.height)).permute(2, 0, 1)[None].float() / 255.0)
    samples = []
    for k in [int(float(v)) for v in str(args.ranges).split(",") if v.strip()]:
        for seed in range(args.seeds):
            sampler = TiltSampler(float(k), float(k), seed=seed)
            for index, (name, upright) in enumerate(zip(names, images, strict=True)):
                pitch, roll = sampler(index)
                tilted = tilt(upright, pitch, roll)[0].clamp(0, 1).mul(255).round().to(torch.uint8)
                samples.append(
                    {
                        "name": name,
                        "kind": kinds.get(name, "unknown"),
                        "range": k,
                        "seed": seed,
                        "gt": (pitch, roll),
                        "image": tilted.permute(1, 2, 0).numpy().copy(),
                    }
                )
    return samples, names


def _error_deg(up: Any, sample: dict[str, Any]) -> float:
    """Geodesic angle (degrees) between an up vector and the sample's true one."""
    truth = up_vector(*sample["gt"]).double().numpy()
    return float(np.degrees(np.arccos(np.clip(np.asarray(up) @ truth, -1.0, 1.0))))


def _errors(estimates: list[Any], samples: list[dict[str, Any]]) -> np.ndarray:
    """Per-sample errors; a declined sample counts 180°."""
    return np.asarray([_error_deg(e.up, s) if e.answered else 180.0 for e, s in zip(estimates, samples, strict=True)])


def _initial_errors(estimates: list[Any], samples: list[dict[str, Any]]) -> list[float | None]:
    """Errors of a refining network's unrefined answers (``extra["initial_up"]``); None where there is none."""
    return [
        None if e.extra.get("initial_up") is None else _error_deg(e.extra["initial_up"], s)
        for e, s in zip(estimates, samples, strict=True)
    ]


def run(args: argparse.Namespace | None = None) -> dict:
    """Score every row; print the tables; return ``{row: {"<group>@±K": metrics}}`` (and the calibration)."""
    args = args or default_arguments()
    samples, names = _tilted_sets(args)
    print(f"{len(names)} panoramas of {args.root} split {args.split}, {len(samples)} tilted samples", flush=True)
    result: dict[str, Any] = {"rows": {}, "samples": len(samples)}
    prior_records = getattr(args, "prior_records", None)
    priors = recorded_priors(prior_records, args.prior_row) if prior_records else None
    table, reliability_table, per_sample = [], [], {}
    for spec in [r.strip() for r in args.rows.split(",") if r.strip()]:
        method = build_row(spec, args.ckpt, args.readout, args.refiner)
        start = time.perf_counter()
        estimates = []
        if priors is not None and isinstance(method, HybridMethod):  # replayed on the stored priors
            for s in samples:
                key = (s["name"], s["range"], s["seed"])
                if key not in priors:
                    raise ValueError(f"{args.prior_records}: no {args.prior_row} record of {key}")
                estimates.append(method.answer(s["image"], priors[key])[0])
        else:
            for k in range(0, len(samples), 8):
                estimates += method.estimate([s["image"] for s in samples[k : k + 8]])
        seconds = (time.perf_counter() - start) / len(samples)
        errors = _errors(estimates, samples)
        per_sample[spec] = (estimates, errors, _initial_errors(estimates, samples))
        groups: dict[str, list[int]] = defaultdict(list)
        for i, s in enumerate(samples):
            for group in ("all", s["kind"]):
                groups[f"{group}@±{s['range']}"].append(i)
        metrics = {}
        for key, idx in sorted(groups.items(), key=lambda kv: (int(kv[0].split("±")[1]), kv[0])):
            e = errors[idx]
            answered = np.asarray([estimates[i].answered for i in idx])
            metrics[key] = {
                "n": len(idx),
                "coverage": float(answered.mean()),
                "acc@2": float((e <= 2).mean()),
                "acc@5": float((e <= 5).mean()),
                "median": float(np.median(e)),
                "confidence": float(np.mean([estimates[i].confidence for i in idx])),
            }
            group, rng = key.split("@")
            table.append([spec, rng, group, len(idx), *(metrics[key][m] for m in ("coverage", "acc@2", "acc@5"))])
            table[-1] += [metrics[key]["median"], seconds]
        bins = reliability(np.asarray([e.confidence for e in estimates]), errors)
        result["rows"][spec] = {"seconds": seconds, **metrics, "reliability": bins}
        for b in bins:
            if b["n"]:
                reliability_table.append([spec, f"{b['low']:.1f}–{b['high']:.1f}", b["n"], b["confidence"]])
                reliability_table[-1] += [b["acc@2"], b["acc@5"]]
    print_table(
        ["row", "tilts", "group", "n", "answered", "up acc@2", "up acc@5", "up median (°)", "s / panorama"],
        table,
        title=f"Real photos ({args.split}), geodesic up error over all samples",
    )
    print_table(
        ["row", "confidence", "n", "mean confidence", "up acc@2", "up acc@5"],
        reliability_table,
        title="Reliability: how often each confidence bin was right (all ranges; acc@5 ≈ confidence if calibrated)",
    )
    if args.fit_calibration:
        described = (
            f"fitted by `upright benchmark real --fit-calibration` on {len(samples)} seeded tilts of {args.root}"
        )
        result["calibration"] = fit_and_save(per_sample, args.fit_calibration, samples, f"{described} ({args.split})")
    save_json(args.json, result)
    if getattr(args, "per_sample", None):
        write_per_sample(args.per_sample, samples, per_sample)
    return result


#: what an answer says of how it was reached (a hybrid's line evidence and prior, a refining network's move), kept
#: in the per-sample records to study confidence rules out of fold
DIAGNOSTICS = (
    "line_confidence", "prior_agreement_deg", "prior_turn_deg", "prior_sigma_deg", "refine_move_deg"
)  # fmt: skip


def per_sample_records(
    spec: str,
    samples: list[dict[str, Any]],
    estimates: list[Any],
    errors: np.ndarray,
    initial_errors: list[float | None] | None = None,
) -> list:
    """One JSON-ready record per sample of a row: what ``upright benchmark compare`` pairs and scores, with the
    raw ``score`` behind the confidence (and a refining network's ``initial_score`` / ``initial_error_deg``; the
    :data:`DIAGNOSTICS` an answer has), from which ``upright benchmark calibrate`` fits confidence curves over
    several runs (e.g. out-of-fold answers)."""
    records = []
    initial_errors = initial_errors or [None] * len(samples)
    for sample, estimate, error, initial_error in zip(samples, estimates, errors, initial_errors, strict=True):
        score, initial_score = estimate.extra.get("score"), estimate.extra.get("initial_score")
        records.append(
            {
                "row": spec,
                "name": sample["name"],
                "kind": sample["kind"],
                "range": sample["range"],
                "seed": sample["seed"],
                "gt_pitch": float(sample["gt"][0]),
                "gt_roll": float(sample["gt"][1]),
                "pitch": float(estimate.pitch) if estimate.answered else None,
                "roll": float(estimate.roll) if estimate.answered else None,
                "error_deg": float(error),
                "source": estimate.source,
                "confidence": float(estimate.confidence),
                "score": None if score is None else float(score),
                "initial_score": None if initial_score is None else float(initial_score),
                "initial_error_deg": None if initial_error is None else float(initial_error),
                **{key: float(estimate.extra[key]) for key in DIAGNOSTICS if key in estimate.extra},
                **_replayable(estimate),
            }
        )
    return records


def _replayable(estimate: Any) -> dict[str, Any]:
    """What a hybrid reads of a prior's estimate beyond the record's angles: the up vector, σ and the unrefined
    answer (``--prior-records`` rebuilds the estimate from them: :func:`recorded_estimate`)."""
    if not estimate.answered:
        return {}
    out: dict[str, Any] = {"up": [float(v) for v in estimate.up], "sigma_deg": float(estimate.sigma_deg)}
    if estimate.extra.get("initial_up") is not None:
        out["initial_up"] = [float(v) for v in estimate.extra["initial_up"]]
        out["initial_confidence"] = float(estimate.extra["initial_confidence"])
        out["initial_sigma_deg"] = float(estimate.extra["initial_sigma_deg"])
    return out


def recorded_estimate(record: dict[str, Any]) -> Any:
    """The :class:`~upright.methods.Estimate` a ``--per-sample`` record of a network row stores (written by this
    version: ``up``, ``sigma_deg`` and the unrefined answer): what the hybrid would have been handed."""
    from upright.methods import Estimate

    if record["pitch"] is None:
        return Estimate.declined()
    if "up" not in record:
        raise ValueError(
            f"record of {record['name']} (row {record['row']}): no 'up' field; re-score the row with this version "
            "to make its records replayable"
        )
    extra: dict[str, Any] = {
        key: record[key] for key in ("score", "initial_score", *DIAGNOSTICS) if record.get(key) is not None
    }
    if "initial_up" in record:
        extra["initial_up"] = np.asarray(record["initial_up"], dtype=np.float64)
        extra["initial_confidence"] = record["initial_confidence"]
        extra["initial_sigma_deg"] = record["initial_sigma_deg"]
    return Estimate(
        up=np.asarray(record["up"], dtype=np.float64),
        confidence=float(record["confidence"]),
        sigma_deg=float(record["sigma_deg"]),
        source=record["source"],
        pitch=float(record["pitch"]),
        roll=float(record["roll"]),
        extra=extra,
    )


def recorded_priors(path: str | Path, row: str) -> dict[tuple[str, int, int], Any]:
    """``{(name, range, seed): Estimate}`` of one row of a ``--per-sample`` file."""
    priors = {}
    for line in Path(path).read_text().splitlines():
        record = json.loads(line)
        if record["row"] == row:
            priors[(record["name"], int(record["range"]), int(record["seed"]))] = recorded_estimate(record)
    if not priors:
        raise ValueError(f"{path}: no records of row {row!r} (--prior-row)")
    return priors


def write_per_sample(path: str | Path, samples: list[dict[str, Any]], rows: dict[str, tuple]) -> None:
    """Write the per-sample records of every row (``{spec: (estimates, errors[, initial errors])}``) to ``path``
    as JSON lines."""
    lines = [json.dumps(r) for spec, row in rows.items() for r in per_sample_records(spec, samples, *row)]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text("\n".join(lines) + "\n")
    print(f"saved {path} ({len(lines)} answers)")


def save_calibration(calibration: Calibration, path: str | Path) -> dict:
    """Save ``calibration`` to ``path`` and print its knots."""
    calibration.save(path)
    rows = []
    for source, curve in calibration.curves.items():
        for score, p, m in zip(curve.scores, curve.probability, curve.median_error, strict=True):
            rows.append([source, curve.samples, round(score, 3), p, m])
    print_table(["source", "samples", "score (knot)", "P(error ≤ 5°)", "median error (°)"], rows, "Calibration")
    print(f"saved {path}")
    return calibration.to_json()


def fit_and_save(
    per_sample: dict[str, tuple[list[Any], np.ndarray, list[float | None]]],
    path: str,
    samples: list[dict[str, Any]],
    description: str,
) -> dict:
    """Fit the curves on this run's answers (:func:`calibration_from_records`), save them to ``path``, print."""
    records = [r for spec, row in per_sample.items() for r in per_sample_records(spec, samples, *row)]
    return save_calibration(calibration_from_records(records, description), path)
