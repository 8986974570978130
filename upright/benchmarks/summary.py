"""`upright benchmark summary`: one row of per-sample answers, pooled over several files, with bootstrap
intervals over panoramas.

The figure a cross-validation reports is one row over every fold's held-out panoramas, each scored by a network
that never saw it; the folds come as one per-sample file each (``upright benchmark real --split fold:K/N
--per-sample foldK.jsonl``)::

    upright benchmark summary fold0.jsonl,fold1.jsonl,fold2.jsonl            # row "default" of each
    upright benchmark summary fold0.jsonl:network:e8r1,fold1.jsonl:network:e8r1
    upright benchmark summary replayed.jsonl:base                             # a replay's answers (variant rows)

For each tilt range, for the ranges pooled and for all / indoor / outdoor panoramas: the samples and panoramas,
acc@2 and acc@5 with a percentile-bootstrap interval that draws whole panoramas (with all their samples of every
file: the tilts of one panorama succeed or fail together), the median error, the confident gross answers (more
than ``--gross-deg`` off at confidence ≥ ``--confident``) and the Brier score of the confidence as P(error ≤ 5°),
as ``upright benchmark compare`` reports them for two sides.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from upright.benchmarks.common import print_table
from upright.benchmarks.compare import (
    add_scoring_arguments,
    confidence_scores,
    load_runs,
    paired_difference,
    run_and_save,
    sample_groups,
    scoring_options,
    split_specs,
)

__all__ = ["accuracy_interval", "add_arguments", "run", "summarise"]


def accuracy_interval(
    errors: np.ndarray,
    clusters: np.ndarray,
    threshold: float,
    *,
    resamples: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float, float]:
    """(acc@threshold, low, high) of N errors, the interval a percentile bootstrap over ``clusters`` (N labels,
    e.g. panorama names) gives: the draws of :func:`~upright.benchmarks.compare.paired_difference` against a side
    that never hits."""
    errors = np.asarray(errors, dtype=float)
    d = paired_difference(
        np.full_like(errors, np.inf), errors, clusters, threshold, resamples=resamples, level=level, seed=seed
    )
    return d.b, d.low, d.high


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        help="per-sample files (upright benchmark real --per-sample, or a replay's answers), comma-separated, "
        "each optionally FILE:ROW; all must hold the same row",
    )
    add_scoring_arguments(parser)


def run(args: argparse.Namespace) -> dict[str, Any] | int:
    """``upright benchmark summary``: :func:`summarise` ``args.files``, print the table, save ``--json``; a bad
    file prints the problem and returns 2."""
    return run_and_save("summary", lambda: summarise(args.files, **scoring_options(args)), args.json)


def summarise(
    files: str,
    *,
    resamples: int = 2000,
    level: float = 0.95,
    seed: int = 0,
    gross_deg: float = 12.0,
    confident: float = 0.7,
) -> dict[str, Any]:
    """The pooled table of one row of ``files`` (``FILE[:ROW]``, comma-separated), printed; returns ``{"files",
    "row", "level", "groups": {"<group>@±K" or "<group>@pooled": {"samples", "panoramas", "acc@2": {"value",
    "low", "high"}, "acc@5": …, "median_deg", "confident_gross", "brier"}}}``."""
    names, row_name, runs = load_runs(split_specs(files), "the files mix")
    records = {(*key, index): record for index, samples in enumerate(runs) for key, record in samples.items()}
    result: dict[str, Any] = {"files": names, "row": row_name, "level": level, "groups": {}}
    table = []
    for label, chosen in sample_groups(records).items():
        errors = np.asarray([records[k]["error_deg"] for k in chosen], dtype=float)
        confidences = np.asarray([records[k].get("confidence") or 0.0 for k in chosen], dtype=float)
        clusters = np.asarray([k[0] for k in chosen])
        entry: dict[str, Any] = {"samples": len(chosen), "panoramas": int(np.unique(clusters).size)}
        for threshold in (2, 5):
            value, low, high = accuracy_interval(
                errors, clusters, threshold, resamples=resamples, level=level, seed=seed
            )
            entry[f"acc@{threshold}"] = {"value": value, "low": low, "high": high}
        entry["median_deg"] = float(np.median(errors))
        entry["confident_gross"], entry["brier"] = confidence_scores(
            errors, confidences, gross_deg=gross_deg, confident=confident
        )
        result["groups"][label] = entry
        group, tilts = label.split("@")
        row = [tilts, group, entry["samples"], entry["panoramas"]]
        row += [f"{entry[k]['value']:.3f} [{entry[k]['low']:.3f}, {entry[k]['high']:.3f}]" for k in ("acc@2", "acc@5")]
        row += [f"{entry['median_deg']:.2f}°", entry["confident_gross"], f"{entry['brier']:.3f}"]
        table.append(row)
    percent = f"{100 * level:g} %"
    print_table(
        ["tilts", "group", "samples", "panoramas", f"acc@2 [{percent}]", f"acc@5 [{percent}]", "median",
         f"> {gross_deg:g}° at conf ≥ {confident:g}", "Brier"],
        table,
        title=f"{result['row']} of {', '.join(names)}: pooled, bootstrap over panoramas",
    )  # fmt: skip
    return result
