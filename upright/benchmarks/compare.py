"""`upright benchmark compare`: two rows of per-sample answers on the same tilted samples, paired, with
bootstrap confidence intervals over panoramas.

A difference of one or two samples in 66 is what another training seed gives; this tells such noise from a
change. Both sides must hold the same samples: ``upright benchmark real --per-sample FILE`` writes one JSON
line per (row, sample) — row, panorama ``name``, ``kind`` (indoor/outdoor), tilt ``range`` and ``seed``, true
and estimated pitch/roll, ``error_deg`` (180 for a declined sample, which counts as a miss), ``source``,
``confidence`` — and two such files (two checkpoints, two recipes) or two rows of one file are compared::

    upright benchmark real --ckpt A.ckpt --rows default --per-sample a.jsonl
    upright benchmark real --ckpt B.ckpt --rows default --per-sample b.jsonl
    upright benchmark compare a.jsonl b.jsonl                # row "default" of each (or each file's only row)
    upright benchmark compare runs.jsonl:vp runs.jsonl:default
    upright benchmark compare base_s100.jsonl,base_s101.jsonl lever_s100.jsonl,lever_s101.jsonl   # over seeds

Comma-separated lists compare run by run (the k-th of A with the k-th of B, e.g. one training seed each) and
pool the pairs; the bootstrap then draws panoramas with all their samples of every pair.

Records written by a replay of the hybrid (``sweeps/results/hybrid_levers/replay.py``) name their row ``variant``
instead of ``row`` (``FILE:base``); both spellings are read.

For each tilt range, for all ranges pooled (``pooled``) and for each group (all / indoor / outdoor): acc@2 and
acc@5 of each side over all samples, their difference B − A with a percentile-bootstrap interval
(:func:`paired_difference`), how many samples only one side got within 5° (B's wins / losses), each side's median
error, its confident gross answers (more than ``--gross-deg`` off at confidence ≥ ``--confident``: answers a user
would trust and should not) and the Brier score of its confidence read as the probability of an answer within 5°
(a declined sample, or one without a confidence, counts as confidence 0). The bootstrap resamples whole panoramas,
not samples: the tilts of one panorama succeed or fail together, so resampling them one by one would give
intervals too narrow.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from upright.benchmarks.common import print_table, save_json

__all__ = [
    "Difference",
    "add_arguments",
    "add_scoring_arguments",
    "compare",
    "confidence_scores",
    "load_per_sample",
    "load_runs",
    "paired_difference",
    "read_per_sample",
    "row_of",
    "run",
    "run_and_save",
    "sample_groups",
    "scoring_options",
    "split_specs",
]

#: the fields of a per-sample line that identify its sample (the same on both sides of a comparison)
SAMPLE_KEY = ("name", "range", "seed")
#: the error within which an answer counts as right for the Brier score of its confidence
BRIER_DEG = 5.0


def row_of(record: dict[str, Any]) -> str:
    """The row a per-sample record belongs to: ``row`` (``upright benchmark real``) or ``variant`` (a replay)."""
    return str(record["row"] if "row" in record else record["variant"])


def confidence_scores(
    errors: np.ndarray, confidences: np.ndarray, *, gross_deg: float = 12.0, confident: float = 0.7
) -> tuple[int, float]:
    """(confident gross answers, Brier score) of N answers: how many are more than ``gross_deg`` off at
    confidence ≥ ``confident``, and the mean of (confidence − [error ≤ 5°])²."""
    errors, confidences = np.asarray(errors, dtype=float), np.asarray(confidences, dtype=float)
    gross = int(np.sum((errors > gross_deg) & (confidences >= confident)))
    return gross, float(np.mean((confidences - (errors <= BRIER_DEG)) ** 2))


@dataclass(frozen=True)
class Difference:
    """acc@threshold of two methods on the same samples and the difference ``b − a`` with its interval.

    Attributes:
        a, b: the fraction of samples within the threshold, each side.
        delta: ``b − a``.
        low, high: the percentile-bootstrap interval of ``delta`` at the level asked.
        wins, losses: samples within the threshold for b only, for a only.
        samples, clusters: paired samples and the panoramas (clusters) they come from.
    """

    a: float
    b: float
    delta: float
    low: float
    high: float
    wins: int
    losses: int
    samples: int
    clusters: int


def paired_difference(
    errors_a: np.ndarray,
    errors_b: np.ndarray,
    clusters: np.ndarray,
    threshold: float,
    *,
    resamples: int = 2000,
    level: float = 0.95,
    seed: int = 0,
) -> Difference:
    """acc@threshold of ``errors_b`` minus that of ``errors_a`` (paired, ``N`` each) with a cluster bootstrap.

    Each of ``resamples`` draws takes as many clusters (``clusters``: N labels, e.g. panorama names) as there
    are, with replacement, with all the samples of each; the interval is the ``(1 ± level) / 2`` percentiles of
    the drawn differences. ``seed`` fixes the draws.
    """
    errors_a, errors_b = np.asarray(errors_a, dtype=float), np.asarray(errors_b, dtype=float)
    if errors_a.shape != errors_b.shape or errors_a.ndim != 1 or len(clusters) != errors_a.size:
        raise ValueError(f"errors {errors_a.shape}, {errors_b.shape} and clusters ({len(clusters)}) must be N each")
    if errors_a.size == 0:
        raise ValueError("no samples to compare")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must lie in (0, 1), got {level}")
    hit_a, hit_b = errors_a <= threshold, errors_b <= threshold
    _, index = np.unique(np.asarray(clusters, dtype=str), return_inverse=True)
    count = np.bincount(index).astype(float)
    sum_a = np.bincount(index, weights=hit_a.astype(float))
    sum_b = np.bincount(index, weights=hit_b.astype(float))
    rng = np.random.default_rng(seed)
    draws = rng.multinomial(count.size, np.full(count.size, 1.0 / count.size), size=resamples).astype(float)
    deltas = (draws @ sum_b - draws @ sum_a) / (draws @ count)
    low, high = np.quantile(deltas, [(1.0 - level) / 2.0, (1.0 + level) / 2.0])
    a, b = float(hit_a.mean()), float(hit_b.mean())
    return Difference(
        a=a,
        b=b,
        delta=b - a,
        low=float(low),
        high=float(high),
        wins=int((hit_b & ~hit_a).sum()),
        losses=int((hit_a & ~hit_b).sum()),
        samples=int(errors_a.size),
        clusters=int(count.size),
    )


def sample_groups(records: dict[tuple, dict[str, Any]]) -> dict[str, list[tuple]]:
    """The keys of ``records`` (``(name, range, seed, …)`` → record) by table group, in table order: per tilt range
    ``all@±K``, ``indoor@±K``, ``outdoor@±K`` (from each record's ``kind``), then, when there are several ranges,
    the same groups with the ranges pooled (``all@pooled``, …)."""
    keys = sorted(records, key=lambda k: (k[1], *k[3:], k[0], k[2]))
    pooled = len({key[1] for key in keys}) > 1
    groups: dict[str, list[tuple]] = defaultdict(list)
    for key in keys:
        for group in ("all", records[key].get("kind", "unknown")):
            groups[f"{group}@±{key[1]}"].append(key)
            if pooled:
                groups[f"{group}@pooled"].append(key)

    def order(label: str) -> tuple:
        group, tilts = label.split("@")
        return (tilts == "pooled", float(tilts[1:]) if tilts != "pooled" else 0.0, group != "all", group)

    return {label: groups[label] for label in sorted(groups, key=order)}


def read_per_sample(path: str | Path) -> list[tuple[int, dict[str, Any]]]:
    """(line number, record) of every line of a per-sample file (``upright benchmark real --per-sample``, or a
    replay's answers); ValueError naming the file and line of one that is not a per-sample record (row or variant,
    sample key, error)."""
    records = []
    for number, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
            tuple(record[k] for k in SAMPLE_KEY), float(record["error_deg"]), row_of(record)
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
            raise ValueError(f"{path}:{number}: not a per-sample line ({error!r})") from None
        records.append((number, record))
    return records


def load_per_sample(spec: str) -> tuple[str, dict[tuple, dict[str, Any]]]:
    """The samples of one row of a per-sample file, keyed by (name, range, seed): ``FILE`` or ``FILE:ROW``.

    Without ``:ROW`` the row is ``default`` when the file holds it, else the file's only row.
    """
    path, row = Path(spec), None
    if not path.is_file():  # FILE:ROW, where the row may hold colons too (hybrid:e8r0)
        for cut in [k for k, char in enumerate(spec) if char == ":"]:
            if Path(spec[:cut]).is_file():
                path, row = Path(spec[:cut]), spec[cut + 1 :]
                break
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such per-sample file (write one with upright benchmark real --per-sample)")
    by_row: dict[str, dict[tuple, dict[str, Any]]] = defaultdict(dict)
    for number, record in read_per_sample(path):
        key, row_name = tuple(record[k] for k in SAMPLE_KEY), row_of(record)
        if key in by_row[row_name]:
            raise ValueError(f"{path}:{number}: row {row_name!r} holds sample {key} twice (two runs in one file?)")
        by_row[row_name][key] = record
    if row is None:
        if "default" in by_row:
            row = "default"
        elif len(by_row) == 1:
            row = next(iter(by_row))
        else:
            raise ValueError(f"{path} holds rows {sorted(by_row)}: name one as {path}:ROW")
    if row not in by_row:
        raise ValueError(f"{path} has no row {row!r}; it holds {sorted(by_row)}")
    return f"{path.name}:{row}", by_row[row]


def load_runs(specs: list[str], mixing: str) -> tuple[list[str], str, list[dict[tuple, dict[str, Any]]]]:
    """The samples of each ``FILE[:ROW]`` spec (:func:`load_per_sample`), all of one row: (their names, the row,
    the samples of each spec). ValueError (``"<mixing> rows […]"``) when they resolve to different rows:
    ``a.jsonl,b.jsonl:ROW`` names ROW for b only, and a would silently fall back to its default row."""
    loaded = [load_per_sample(spec) for spec in specs]
    names = [name for name, _ in loaded]
    rows = {row_of(next(iter(samples.values()))) for _, samples in loaded}
    if len(rows) > 1:
        raise ValueError(f"{mixing} rows {sorted(rows)} ({', '.join(names)}): give every file its :ROW")
    return names, rows.pop(), [samples for _, samples in loaded]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "a",
        help="per-sample file (upright benchmark real --per-sample), optionally FILE:ROW; several: comma-separated, "
        "each with its :ROW",
    )
    parser.add_argument("b", help="the other side, compared as b − a (as many files as a, paired in order)")
    add_scoring_arguments(parser)


def add_scoring_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of the bootstrap and of the confidence scores, and ``--json`` (compare and summary share them)."""
    parser.add_argument("--resamples", type=int, default=2000, help="bootstrap draws")
    parser.add_argument("--level", type=float, default=0.95, help="level of the intervals")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap draws")
    parser.add_argument("--gross-deg", type=float, default=12.0, help="an answer further off than this is gross")
    parser.add_argument("--confident", type=float, default=0.7, help="a confidence from which a user trusts an answer")
    parser.add_argument("--json", default=None, help="also save the numbers here")


def scoring_options(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of :func:`compare` / ``summarise`` that :func:`add_scoring_arguments` parsed."""
    return {k: getattr(args, k) for k in ("resamples", "level", "seed", "gross_deg", "confident")}


def split_specs(side: str) -> list[str]:
    """``FILE[:ROW]`` specs of a comma-separated list; ValueError when it names none."""
    specs = [spec.strip() for spec in str(side).split(",") if spec.strip()]
    if not specs:
        raise ValueError("no per-sample file given")
    return specs


def run(args: argparse.Namespace) -> dict[str, Any] | int:
    """``upright benchmark compare``: :func:`compare` ``args.a`` with ``args.b``, print the table, save ``--json``;
    a bad file or unpaired samples print the problem and return 2."""
    return run_and_save("compare", lambda: compare(args.a, args.b, **scoring_options(args)), args.json)


def run_and_save(command: str, make: Callable[[], dict[str, Any]], json_path: str | None) -> dict[str, Any] | int:
    """``make()`` saved to ``json_path`` (when given) and returned; a bad file (FileNotFoundError, ValueError)
    printed as ``upright benchmark COMMAND: problem`` on stderr and returned as exit status 2."""
    try:
        result = make()
    except (FileNotFoundError, ValueError) as error:
        print(f"upright benchmark {command}: {error}", file=sys.stderr)
        return 2
    save_json(json_path, result)
    return result


def compare(
    a_side: str,
    b_side: str,
    *,
    resamples: int = 2000,
    level: float = 0.95,
    seed: int = 0,
    gross_deg: float = 12.0,
    confident: float = 0.7,
) -> dict[str, Any]:
    """The paired table of ``a_side`` against ``b_side`` (``FILE[:ROW]``, comma-separated for several runs),
    printed; returns ``{"a", "b", "level", "groups": {"<group>@±K" or "<group>@pooled": {"acc@2": Difference
    fields, "acc@5": …, "median_deg", "confident_gross", "brier": {"a", "b"}}}}``."""
    specs_a, specs_b = split_specs(a_side), split_specs(b_side)
    if len(specs_a) != len(specs_b):
        raise ValueError(f"{len(specs_a)} runs on side A and {len(specs_b)} on side B: compare them pair by pair")
    names_a, _, runs_a = load_runs(specs_a, "side A mixes")
    names_b, _, runs_b = load_runs(specs_b, "side B mixes")
    a: dict[tuple, dict[str, Any]] = {}
    b: dict[tuple, dict[str, Any]] = {}
    for pair, (name_a, samples_a, name_b, samples_b) in enumerate(zip(names_a, runs_a, names_b, runs_b, strict=True)):
        if set(samples_a) != set(samples_b):
            only_a, only_b = sorted(set(samples_a) - set(samples_b)), sorted(set(samples_b) - set(samples_a))
            raise ValueError(
                f"{name_a} and {name_b} hold different samples ({len(only_a)} only in the first, e.g. "
                f"{only_a[:2]}; {len(only_b)} only in the second, e.g. {only_b[:2]}): score both on the same "
                "--root, --split, --ranges and --seeds"
            )
        a.update({(*key, pair): record for key, record in samples_a.items()})
        b.update({(*key, pair): record for key, record in samples_b.items()})
    name_a, name_b = ", ".join(names_a), ", ".join(names_b)
    groups = sample_groups(a)
    result: dict[str, Any] = {"a": name_a, "b": name_b, "level": level, "groups": {}}
    table = []
    for label, chosen in groups.items():
        errors_a = np.asarray([a[k]["error_deg"] for k in chosen], dtype=float)
        errors_b = np.asarray([b[k]["error_deg"] for k in chosen], dtype=float)
        clusters = np.asarray([k[0] for k in chosen])
        differences = {
            f"acc@{t}": paired_difference(errors_a, errors_b, clusters, t, resamples=resamples, level=level, seed=seed)
            for t in (2, 5)
        }
        result["groups"][label] = {key: asdict(d) for key, d in differences.items()}
        medians = (float(np.median(errors_a)), float(np.median(errors_b)))
        result["groups"][label]["median_deg"] = {"a": medians[0], "b": medians[1]}
        scores = [
            confidence_scores(
                errors,
                np.asarray([side[k].get("confidence") or 0.0 for k in chosen], dtype=float),
                gross_deg=gross_deg,
                confident=confident,
            )
            for side, errors in ((a, errors_a), (b, errors_b))
        ]
        result["groups"][label]["confident_gross"] = {"a": scores[0][0], "b": scores[1][0]}
        result["groups"][label]["brier"] = {"a": scores[0][1], "b": scores[1][1]}
        group, tilts = label.split("@")
        row = [tilts, group, len(chosen), differences["acc@2"].clusters]
        for d in differences.values():
            row += [f"{d.a:.3f}", f"{d.b:.3f}", f"{d.delta:+.3f} [{d.low:+.3f}, {d.high:+.3f}]"]
        row.append(f"{differences['acc@5'].wins} / {differences['acc@5'].losses}")
        row.append(f"{medians[0]:.2f}° / {medians[1]:.2f}°")
        row.append(f"{scores[0][0]} / {scores[1][0]}")
        row.append(f"{scores[0][1]:.3f} / {scores[1][1]:.3f}")
        table.append(row)
    percent = f"{100 * level:g} %"
    print_table(
        ["tilts", "group", "samples", "panoramas", "A acc@2", "B acc@2", f"B − A acc@2 [{percent}]", "A acc@5",
         "B acc@5", f"B − A acc@5 [{percent}]", "B wins / losses @5", "median A / B",
         f"> {gross_deg:g}° at conf ≥ {confident:g} A / B", "Brier A / B"],
        table,
        title=f"A = {name_a}, B = {name_b}: paired, bootstrap over panoramas",
    )  # fmt: skip
    return result
