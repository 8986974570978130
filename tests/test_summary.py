"""upright.benchmarks.summary: one row pooled over per-sample files with a bootstrap over panoramas."""

from __future__ import annotations

import json

import numpy as np
import pytest

from upright.benchmarks.summary import accuracy_interval, summarise
from upright.cli.main import main


def test_accuracy_interval_matches_a_loop_over_drawn_panoramas() -> None:
    rng = np.random.default_rng(11)
    clusters = np.repeat([f"pano_{k:02d}" for k in range(15)], 2)
    errors = rng.exponential(3.0, clusters.size)
    value, low, high = accuracy_interval(errors, clusters, 2.0, resamples=300, level=0.9, seed=4)
    names = np.unique(clusters)
    members = {n: np.flatnonzero(clusters == n) for n in names}
    draws = np.random.default_rng(4).multinomial(len(names), np.full(len(names), 1.0 / len(names)), size=300)
    accs = [np.mean(errors[np.concatenate([np.repeat(members[n], c) for n, c in zip(names, d, strict=True)])] <= 2)
            for d in draws]  # fmt: skip
    assert value == pytest.approx(np.mean(errors <= 2.0))
    assert (low, high) == pytest.approx(tuple(np.quantile(accs, [0.05, 0.95])))
    assert low < value < high


def _fold(path, answers, row="default"):
    lines = [
        json.dumps(
            {
                "row": row,
                "name": name,
                "kind": kind,
                "range": rng,
                "seed": 0,
                "error_deg": error,
                "confidence": confidence,
            }
        )  # fmt: skip
        for name, kind, rng, error, confidence in answers
    ]
    path.write_text("\n".join(lines) + "\n")


def test_summary_pools_the_folds_and_names_a_mix_of_rows(tmp_path, capsys) -> None:
    f0, f1 = tmp_path / "fold0.jsonl", tmp_path / "fold1.jsonl"
    _fold(f0, [("p1", "indoor", 30, 1.0, 0.9), ("p1", "indoor", 60, 3.0, 0.8), ("p2", "outdoor", 30, 20.0, 0.75)])
    _fold(f1, [("p3", "outdoor", 30, 1.5, None), ("p3", "outdoor", 60, 30.0, 0.2)])
    result = summarise(f"{f0},{f1}", resamples=200)
    groups = result["groups"]
    assert list(groups) == [
        "all@±30", "indoor@±30", "outdoor@±30", "all@±60", "indoor@±60", "outdoor@±60",
        "all@pooled", "indoor@pooled", "outdoor@pooled",
    ]  # fmt: skip
    assert (groups["all@±30"]["samples"], groups["all@±30"]["panoramas"]) == (3, 3)
    assert groups["all@±30"]["acc@2"]["value"] == pytest.approx(2 / 3)
    assert groups["all@pooled"]["acc@5"]["value"] == pytest.approx(3 / 5)
    assert groups["all@pooled"]["panoramas"] == 3 and groups["all@pooled"]["median_deg"] == 3.0
    assert groups["outdoor@±30"]["confident_gross"] == 1  # p2: 20° at 0.75; p3's 30° is at 0.2
    # p3 at ±30° has no confidence: counted as 0, so (0 − 1)²
    assert groups["outdoor@±30"]["brier"] == pytest.approx((0.75**2 + 1.0) / 2)
    assert result["row"] == "default" and result["files"] == ["fold0.jsonl:default", "fold1.jsonl:default"]
    _fold(f1, [("p3", "outdoor", 30, 1.5, 0.9)], row="vp")
    with pytest.raises(ValueError, match=r"mix rows \['default', 'vp'\]"):
        summarise(f"{f0},{f1}:vp")
    # the command: the table on stdout, the numbers in --json, a bad file as exit status 2 with its name
    out = tmp_path / "cv.json"
    assert main(["benchmark", "summary", f"{f1}", "--resamples", "50", "--json", str(out)]) == 0
    assert "pooled, bootstrap over panoramas" in capsys.readouterr().out
    assert json.loads(out.read_text())["groups"]["all@±30"]["samples"] == 1
    assert main(["benchmark", "summary", str(tmp_path / "missing.jsonl")]) == 2
    assert "missing.jsonl" in capsys.readouterr().err
