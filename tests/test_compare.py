"""upright.benchmarks.compare: paired accuracy differences with a bootstrap over panoramas."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from upright.benchmarks.compare import compare, confidence_scores, load_per_sample, paired_difference, run


def _reference_interval(errors_a, errors_b, clusters, threshold, resamples, level, seed):
    """The same cluster bootstrap written out as a loop: draw panoramas, pool their samples, difference."""
    names = np.unique(clusters)
    members = {n: np.flatnonzero(clusters == n) for n in names}
    rng = np.random.default_rng(seed)
    draws = rng.multinomial(len(names), np.full(len(names), 1.0 / len(names)), size=resamples)
    deltas = []
    for counts in draws:
        index = np.concatenate([np.repeat(members[n], c) for n, c in zip(names, counts, strict=True)])
        deltas.append(np.mean(errors_b[index] <= threshold) - np.mean(errors_a[index] <= threshold))
    return np.quantile(deltas, [(1 - level) / 2, (1 + level) / 2])


def test_paired_difference_matches_a_loop_over_drawn_panoramas() -> None:
    rng = np.random.default_rng(3)
    clusters = np.repeat([f"pano_{k:02d}" for k in range(12)], 3)
    errors_a = rng.exponential(4.0, clusters.size)
    errors_b = errors_a * rng.uniform(0.3, 1.4, clusters.size)
    d = paired_difference(errors_a, errors_b, clusters, 5.0, resamples=400, level=0.9, seed=7)
    low, high = _reference_interval(errors_a, errors_b, clusters, 5.0, 400, 0.9, 7)
    assert (d.low, d.high) == pytest.approx((low, high))
    assert d.a == pytest.approx(np.mean(errors_a <= 5)) and d.b == pytest.approx(np.mean(errors_b <= 5))
    assert d.delta == pytest.approx(d.b - d.a) and d.low <= d.delta <= d.high
    assert d.wins == int(np.sum((errors_b <= 5) & (errors_a > 5)))
    assert d.losses == int(np.sum((errors_a <= 5) & (errors_b > 5)))
    assert (d.samples, d.clusters) == (36, 12)


def test_the_interval_resamples_panoramas_not_samples() -> None:
    # B gains on 2 of 10 panoramas, on all three tilts of each: as panoramas the evidence is 2 of 10, which a
    # sample-wise bootstrap (30 independent samples) would take for more.
    clusters = np.repeat(np.arange(10).astype(str), 3)
    errors_a = np.full(30, 9.0)
    errors_b = errors_a.copy()
    errors_b[:6] = 1.0
    by_panorama = paired_difference(errors_a, errors_b, clusters, 5.0, seed=0)
    by_sample = paired_difference(errors_a, errors_b, np.arange(30).astype(str), 5.0, seed=0)
    assert by_panorama.delta == by_sample.delta == pytest.approx(0.2)
    assert by_panorama.high - by_panorama.low > 1.3 * (by_sample.high - by_sample.low)
    assert by_panorama.low == pytest.approx(0.0)  # a draw without either gaining panorama exists
    same = paired_difference(errors_a, errors_a, clusters, 5.0)
    assert (same.delta, same.low, same.high, same.wins, same.losses) == (0.0, 0.0, 0.0, 0, 0)


def test_paired_difference_refuses_unpaired_input() -> None:
    with pytest.raises(ValueError, match="must be N each"):
        paired_difference(np.zeros(3), np.zeros(4), np.zeros(3), 2.0)
    with pytest.raises(ValueError, match="no samples"):
        paired_difference(np.zeros(0), np.zeros(0), np.zeros(0), 2.0)
    with pytest.raises(ValueError, match="level"):
        paired_difference(np.zeros(2), np.zeros(2), np.zeros(2), 2.0, level=1.5)


def _write(path, rows):
    lines = []
    for row, name, kind, rng, seed, error in rows:
        lines.append(
            json.dumps(
                {
                    "row": row,
                    "name": name,
                    "kind": kind,
                    "range": rng,
                    "seed": seed,
                    "error_deg": error,
                    "source": "manhattan",
                    "confidence": 0.9,
                }  # fmt: skip
            )
        )
    path.write_text("\n".join(lines) + "\n")


def _args(a, b, **kw):
    return argparse.Namespace(
        a=str(a), b=str(b), resamples=200, level=0.95, seed=0, json=kw.get("json"), gross_deg=12.0, confident=0.7
    )


def test_compare_pairs_two_files_and_two_rows_of_one(tmp_path) -> None:
    samples = [("p1", "indoor"), ("p2", "outdoor"), ("p3", "outdoor")]
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    _write(a, [("default", n, k, 30, s, 3.0) for n, k in samples for s in (0, 1)])
    _write(b, [("default", n, k, 30, s, 1.0 if n == "p2" else 3.0) for n, k in samples for s in (0, 1)])
    result = run(_args(a, b, json=str(tmp_path / "out.json")))
    assert result["groups"]["all@±30"]["acc@2"]["delta"] == pytest.approx(2 / 6)
    assert result["groups"]["outdoor@±30"]["acc@2"]["wins"] == 2
    assert result["groups"]["indoor@±30"]["acc@2"]["delta"] == 0.0
    assert result["groups"]["all@±30"]["acc@5"]["delta"] == 0.0
    assert result["groups"]["outdoor@±30"]["median_deg"] == {"a": 3.0, "b": 2.0}  # p2 at 1°, p3 at 3°
    assert json.loads((tmp_path / "out.json").read_text())["b"] == "b.jsonl:default"
    # two rows of one file; without :ROW a file of several rows and no "default" is ambiguous
    both = tmp_path / "both.jsonl"
    _write(
        both, [("vp", n, k, 30, 0, 180.0) for n, k in samples] + [("hybrid:e8r0", n, k, 30, 0, 4.0) for n, k in samples]
    )
    assert run(_args(f"{both}:vp", f"{both}:hybrid:e8r0"))["groups"]["all@±30"]["acc@5"]["delta"] == 1.0
    with pytest.raises(ValueError, match="name one as"):
        load_per_sample(str(both))
    with pytest.raises(ValueError, match="no row 'hybrid'"):
        load_per_sample(f"{both}:hybrid")
    # a comma list whose :ROW is given for its last file only would compare the first file's default row
    _write(a, [(row, n, k, 30, s, 3.0) for row in ("default", "vp") for n, k in samples for s in (0, 1)])
    with pytest.raises(ValueError, match=r"side A mixes rows \['default', 'vp'\]"):
        compare(f"{a},{a}:vp", f"{b}:default,{b}:default")


def test_compare_names_the_file_and_the_problem(tmp_path) -> None:
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    _write(a, [("default", "p1", "indoor", 30, 0, 1.0), ("default", "p2", "indoor", 30, 0, 1.0)])
    _write(b, [("default", "p1", "indoor", 30, 0, 1.0), ("default", "p2", "indoor", 60, 0, 1.0)])
    with pytest.raises(ValueError, match="hold different samples"):
        compare(str(a), str(b))
    assert run(_args(a, b)) == 2  # the command prints the problem instead
    with pytest.raises(FileNotFoundError, match="missing.jsonl"):
        load_per_sample(str(tmp_path / "missing.jsonl"))
    _write(tmp_path / "twice.jsonl", [("default", "p1", "indoor", 30, 0, 1.0)] * 2)
    with pytest.raises(ValueError, match=r"twice.jsonl:2: row 'default' holds sample \('p1', 30, 0\) twice"):
        load_per_sample(str(tmp_path / "twice.jsonl"))
    (tmp_path / "bad.jsonl").write_text('{"row": "default", "name": "p1"}\n')
    with pytest.raises(ValueError, match=r"bad.jsonl:1: not a per-sample line"):
        load_per_sample(str(tmp_path / "bad.jsonl"))


def test_compare_pools_runs_pair_by_pair(tmp_path) -> None:
    # two seeds per side: the k-th file of A against the k-th of B; panoramas are drawn with both seeds' samples
    names = [("p1", "indoor"), ("p2", "outdoor")]
    for side, seed, good in (("a", 0, ()), ("a", 1, ("p1",)), ("b", 0, ("p2",)), ("b", 1, ("p1", "p2"))):
        _write(
            tmp_path / f"{side}{seed}.jsonl", [("default", n, k, 30, 0, 1.0 if n in good else 9.0) for n, k in names]
        )
    a = f"{tmp_path / 'a0.jsonl'},{tmp_path / 'a1.jsonl'}"
    b = f"{tmp_path / 'b0.jsonl'},{tmp_path / 'b1.jsonl'}"
    groups = run(_args(a, b))["groups"]
    pooled = groups["all@±30"]["acc@2"]
    assert (pooled["samples"], pooled["clusters"]) == (4, 2)
    assert pooled["a"] == 0.25 and pooled["b"] == 0.75 and (pooled["wins"], pooled["losses"]) == (2, 0)
    assert groups["outdoor@±30"]["acc@2"]["delta"] == 1.0
    with pytest.raises(ValueError, match="pair by pair"):
        compare(a, str(tmp_path / "b0.jsonl"))


def test_confidence_scores_match_a_loop() -> None:
    rng = np.random.default_rng(5)
    errors, confidences = rng.exponential(6.0, 40), rng.uniform(0.0, 1.0, 40)
    gross, brier = confidence_scores(errors, confidences, gross_deg=12.0, confident=0.7)
    assert gross == sum(1 for e, c in zip(errors, confidences, strict=True) if e > 12.0 and c >= 0.7) > 0
    expected = sum((c - (1.0 if e <= 5.0 else 0.0)) ** 2 for e, c in zip(errors, confidences, strict=True)) / 40
    assert brier == pytest.approx(expected)


def test_compare_reads_replayed_answers_pools_the_ranges_and_counts_confident_gross_answers(tmp_path) -> None:
    # a replay names its rows `variant`; p2 at ±60° turns gross and confident on side B
    def replay(path, bad):
        lines = []
        for name, kind in (("p1", "indoor"), ("p2", "outdoor")):
            for rng in (30, 60):
                error, confidence = (20.0, 0.9) if (name, rng) == bad else (1.0, 0.8)
                record = {"variant": "base", "fold": 0, "name": name, "kind": kind, "range": rng, "seed": 0}
                lines.append(json.dumps(record | {"error_deg": error, "confidence": confidence}))
        path.write_text("\n".join(lines) + "\n")

    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    replay(a, bad=None)
    replay(b, bad=("p2", 60))
    groups = run(_args(a, b))["groups"]
    assert list(groups)[-3:] == ["all@pooled", "indoor@pooled", "outdoor@pooled"]
    assert groups["all@pooled"]["acc@2"]["samples"] == 4 and groups["all@pooled"]["acc@2"]["delta"] == -0.25
    assert groups["all@±60"]["confident_gross"] == {"a": 0, "b": 1}
    assert groups["all@±30"]["confident_gross"] == {"a": 0, "b": 0}
    assert groups["outdoor@pooled"]["brier"]["a"] == pytest.approx(0.04)  # (0.8 − 1)² on both
    assert groups["outdoor@pooled"]["brier"]["b"] == pytest.approx((0.04 + 0.81) / 2)
    assert load_per_sample(f"{a}:base")[0] == "a.jsonl:base"
    (tmp_path / "neither.jsonl").write_text('{"name": "p1", "range": 30, "seed": 0, "error_deg": 1.0}\n')
    with pytest.raises(ValueError, match="neither.jsonl:1: not a per-sample line"):
        load_per_sample(str(tmp_path / "neither.jsonl"))
