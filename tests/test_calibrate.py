"""`upright benchmark calibrate`: curves fitted on the pooled per-sample answers of several runs."""

from __future__ import annotations

import argparse
import json

import numpy as np

from upright.benchmarks import calibrate
from upright.benchmarks.real import per_sample_records
from upright.methods.base import Estimate
from upright.methods.calibration import Calibration, calibration_from_records, network_row


def _records(row: str, seed: int, n: int = 40) -> list[dict]:
    rng = np.random.default_rng(seed)
    samples, estimates, errors = [], [], []
    for i in range(n):
        spread = float(rng.uniform(0, 10))
        samples.append({"name": f"p{seed}_{i}", "kind": "outdoor", "range": 30, "seed": 0, "gt": (1.0, 2.0)})
        extra = {"score": -spread, "initial_score": -2 * spread}
        estimates.append(Estimate.from_up(np.array([0.0, 0.0, 1.0]), confidence=0.5, sigma_deg=3.0, extra=extra))
        errors.append(spread * 1.5)  # a wider spread, a larger error
    return per_sample_records(row, samples, estimates, np.asarray(errors), [3 * e for e in errors])


def test_pooled_runs_give_one_curve_per_source(tmp_path) -> None:
    files = []
    for seed in (0, 1):
        path = tmp_path / f"fold{seed}.jsonl"
        path.write_text("\n".join(json.dumps(r) for r in _records(network_row(), seed) + _records("vp", seed)))
        files.append(path)
    out = tmp_path / "pooled.calibration.json"
    args = argparse.Namespace(per_sample=files, out=out, force=False)
    assert calibrate.run(args) == 0
    pooled = Calibration.load(out)
    assert pooled.curves["network"].samples == 80  # both runs, the network row of the default's switches only
    assert pooled.curves["network_initial"].samples == 80  # where the records hold an unrefined answer
    p = pooled.curves["network"].probability
    assert p == sorted(p) and p[-1] == 1.0 and p[0] == 0.0  # sure where the spread is small
    alone = calibration_from_records(_records(network_row(), 0), "")
    assert alone.curves["network"].samples == 40
    assert calibrate.run(args) == 2  # never written over without --force
    stale = tmp_path / "old.jsonl"
    stale.write_text(json.dumps({"row": "default", "error_deg": 1.0}) + "\n")
    assert calibrate.run(argparse.Namespace(per_sample=[stale], out=tmp_path / "x.json", force=False)) == 2
    broken = tmp_path / "broken.jsonl"
    broken.write_text("{not json\n")
    assert calibrate.run(argparse.Namespace(per_sample=[broken], out=tmp_path / "y.json", force=False)) == 2


def test_a_hybrid_answer_keeps_what_it_says_of_its_prior() -> None:
    # the rules on line answers far from the prior are studied out of fold from these fields
    extra = {"score": 0.1, "prior_turn_deg": 7.5, "prior_agreement_deg": 3.0, "unrelated": 1.0}
    estimate = Estimate.from_up(np.array([0.0, 0.0, 1.0]), confidence=0.5, sigma_deg=3.0, extra=extra)
    sample = {"name": "p", "kind": "outdoor", "range": 30, "seed": 0, "gt": (1.0, 2.0)}
    (record,) = per_sample_records("default", [sample], [estimate], np.asarray([2.0]))
    assert record["prior_turn_deg"] == 7.5 and record["prior_agreement_deg"] == 3.0
    assert "unrelated" not in record and "line_confidence" not in record


def test_keep_carries_named_curves_of_the_previous_file_over(tmp_path) -> None:
    fold = tmp_path / "fold.jsonl"
    fold.write_text("\n".join(json.dumps(r) for r in _records(network_row(), 0)))
    out = tmp_path / "shipped.calibration.json"
    previous = calibration_from_records(_records(network_row(), 1, n=25), "older")
    previous.curves["network_two_view"] = previous.curves["network"]  # fitted on rows of its own
    previous.save(out)

    def refit(keep: list[str], force: bool = True) -> int:
        return calibrate.run(argparse.Namespace(per_sample=[fold], out=out, force=force, keep=keep))

    assert refit(["network_two_view*"], force=False) == 2  # --keep replaces --out: still only with --force
    assert refit(["no_such_curve"]) == 2 and Calibration.load(out).description == "older"
    assert refit(["network_two_view*"]) == 0
    refitted = Calibration.load(out)
    assert refitted.curves["network"].samples == 40  # refitted on the fold
    assert refitted.curves["network_two_view"].samples == 25  # carried over unchanged
    assert "network_two_view kept" in refitted.description
    assert refit([]) == 0 and "network_two_view" not in Calibration.load(out).curves  # without --keep: refitted only
