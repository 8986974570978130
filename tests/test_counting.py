"""Correct counting: a declined sample is a miss under every error; each test sample counts once under DDP."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from upright.geometry import up_vector, up_vector_to_angles
from upright.methods.base import Estimate, Method
from upright.metrics import AngleMetrics
from upright.metrics.functional import paper_angle_error
from upright.systems.method import MethodSystem

ROOT = Path(__file__).resolve().parents[1]
TRUTH = torch.tensor([[30.0, 88.0]], dtype=torch.float64)  # |roll| = 88°: the antipode is a "hit" at 4.0°


class Declines(Method):
    name = "declines"

    def estimate(self, images):
        return [Estimate.declined() for _ in images]


def test_the_antipode_would_be_a_hit_under_the_combined_error() -> None:
    antipode = up_vector_to_angles(-up_vector(*TRUTH[0].tolist()).double())[None]
    assert paper_angle_error(antipode, TRUTH).item() == pytest.approx(4.0, abs=0.05)  # why it must not stand in


def test_a_declined_sample_is_a_miss_under_every_error_at_roll_88() -> None:
    metric = AngleMetrics("test")
    metric.update(torch.full((1, 2), float("nan"), dtype=torch.float64), TRUTH)
    out = metric.compute()
    for error in ("angle", "up"):
        assert out[f"test/{error}/acc@5"] == 0.0 and out[f"test/{error}/acc@12"] == 0.0
        assert out[f"test/{error}/median"] == 180.0


def test_method_system_scores_a_declined_sample_as_a_miss() -> None:
    system = MethodSystem(Declines())
    batch = {
        "erp": torch.zeros(1, 3, 16, 32),
        "upright": torch.zeros(1, 3, 16, 32),
        "angles": TRUTH.float(),
        "index": torch.tensor([0]),
        "source": ["s"],
    }
    system.test_step(batch, 0)
    out = system.all_metrics.compute()
    assert out["test/angle/acc@5"] == 0.0 and out["test/up/acc@5"] == 0.0


def test_repeated_sample_ids_count_once() -> None:
    metric = AngleMetrics("test")
    pred = torch.tensor([[1.0, 0.0], [10.0, 0.0], [0.0, 0.0]])
    target = torch.zeros(3, 2)
    metric.update(pred, target, torch.tensor([0, 1, 2]))
    metric.update(pred[:1] + 50, target[:1], torch.tensor([0]))  # DDP's padding: sample 0 again
    samples = metric.per_sample()
    assert samples["ids"].tolist() == [0, 1, 2] and samples["up"].tolist() == pytest.approx([1.0, 10.0, 0.0])


def test_only_rank_zero_writes_the_run_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from lightning.fabric.utilities.rank_zero import rank_zero_only
    from omegaconf import OmegaConf

    from upright.cli.train import prepare_run_dir, write_metrics

    cfg = OmegaConf.create({"paths": {"output_dir": str(tmp_path / "run")}, "task_name": "t", "seed": 1})
    monkeypatch.setattr(rank_zero_only, "rank", 1)
    prepare_run_dir(cfg)
    write_metrics(tmp_path / "run", {"a": 1.0})
    assert not any((tmp_path / "run").glob("*.json")) and not (tmp_path / "run" / "config.yaml").exists()
    monkeypatch.setattr(rank_zero_only, "rank", 0)
    prepare_run_dir(cfg)
    write_metrics(tmp_path / "run", {"a": 1.0})
    assert {p.name for p in (tmp_path / "run").iterdir()} >= {"config.yaml", "run.json", "metrics.json"}


@pytest.mark.slow
def test_two_process_ddp_test_counts_an_odd_test_set_once(tmp_path: Path) -> None:
    """2 CPU ranks (gloo), 5 test samples: DistributedSampler would pad to 6 (sample 0 twice)."""
    run_dir = tmp_path / "ddp"
    command = [sys.executable, str(ROOT / "eval.py"), "method=identity", "data.test.length=5", "data.height=32",
               "data.eval_batch_size=2", "data.test.kind=indoor", "trainer=ddp", "trainer.accelerator=cpu",
               "trainer.devices=2", "trainer.sync_batchnorm=false", "print_metrics=false", "logger=csv",
               f"hydra.run.dir={run_dir}"]  # fmt: skip
    for _ in range(2):  # gloo's localhost TCP pair now and then drops at the first broadcast: one retry
        result = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
        if result.returncode == 0 or "Connection closed by peer" not in result.stderr:
            break
    assert result.returncode == 0, result.stderr[-3000:]
    for name in ("estimates_test.csv", "predictions_test.csv"):
        with (run_dir / name).open() as handle:
            ids = [int(row["index"]) for row in csv.DictReader(handle)]
        assert sorted(ids) == [0, 1, 2, 3, 4], (name, ids)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    tilts = np.loadtxt(run_dir / "tilts_test.csv", delimiter=",", skiprows=1, usecols=(2, 3), ndmin=2)
    tilt = np.degrees(np.arccos(np.cos(np.radians(tilts[:, 0])) * np.cos(np.radians(tilts[:, 1]))))
    assert metrics["test/up/mean"] == pytest.approx(tilt.mean(), abs=1e-3)  # the identity's error: the tilt
