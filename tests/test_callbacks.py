"""The suite's Lightning callbacks, on a tiny linear model: the schedule and the clock survive a resume."""

from __future__ import annotations

import math

import lightning as L
import pytest
import torch
from torch import nn
from torch.utils.data import DataLoader, TensorDataset

from upright.callbacks import CosineToEnd, ElapsedTime

BASE_LR, STEPS, WARMUP, MIN_RATIO = 0.1, 10, 0.2, 0.01


class _Linear(L.LightningModule):
    def __init__(self) -> None:
        super().__init__()
        self.layer = nn.Linear(2, 1)
        self.lrs: list[tuple[int, float]] = []

    def training_step(self, batch: list[torch.Tensor], idx: int) -> torch.Tensor:
        self.lrs.append((self.global_step, self.optimizers().param_groups[0]["lr"]))
        return self.layer(batch[0]).pow(2).mean()

    def configure_optimizers(self) -> torch.optim.Optimizer:
        return torch.optim.AdamW(self.parameters(), lr=BASE_LR)


def _fit(tmp_path, ckpt_path: str | None = None, stop_at: int | None = None) -> tuple[_Linear, L.Trainer]:
    """Train the 10-step schedule (resumed from ``ckpt_path``); with ``stop_at``, stop after that many steps, as
    a killed job would, and checkpoint there as ``tmp_path/stopped.ckpt``."""

    class _Stop(L.Callback):
        def on_train_batch_end(self, trainer: L.Trainer, *args: object) -> None:
            if trainer.global_step >= stop_at:
                trainer.should_stop = True

    model = _Linear()
    trainer = L.Trainer(
        max_steps=STEPS,
        callbacks=[CosineToEnd(warmup=WARMUP, min_lr_ratio=MIN_RATIO), ElapsedTime()] + ([_Stop()] if stop_at else []),
        default_root_dir=tmp_path,
        logger=False,
        enable_progress_bar=False,
        enable_model_summary=False,
        enable_checkpointing=False,
    )
    trainer.fit(model, DataLoader(TensorDataset(torch.randn(4, 2)), batch_size=1), ckpt_path=ckpt_path)
    if stop_at:
        trainer.save_checkpoint(tmp_path / "stopped.ckpt")
    return model, trainer


def _expected(step: int) -> float:
    f = step / STEPS
    if f < WARMUP:
        return BASE_LR * (MIN_RATIO + (1 - MIN_RATIO) * f / WARMUP)
    progress = (f - WARMUP) / (1 - WARMUP)
    return BASE_LR * (MIN_RATIO + (1 - MIN_RATIO) * 0.5 * (1 + math.cos(math.pi * progress)))


def test_cosine_to_end_follows_its_formula_and_continues_after_a_resume(tmp_path) -> None:
    straight, _ = _fit(tmp_path / "straight")
    assert [s for s, _ in straight.lrs] == list(range(STEPS))
    assert [lr for _, lr in straight.lrs] == pytest.approx([_expected(s) for s in range(STEPS)])

    _fit(tmp_path, stop_at=6)
    resumed, _ = _fit(tmp_path / "second", ckpt_path=str(tmp_path / "stopped.ckpt"))
    # The restored optimiser holds the decayed rate of step 6; the schedule must scale the configured one.
    assert [s for s, _ in resumed.lrs] == list(range(6, STEPS))
    assert [lr for _, lr in resumed.lrs] == pytest.approx([_expected(s) for s in range(6, STEPS)])


def test_elapsed_time_keeps_the_minutes_before_a_resume(tmp_path) -> None:
    _fit(tmp_path, stop_at=6)
    ckpt = tmp_path / "stopped.ckpt"
    state = torch.load(ckpt, weights_only=True)
    key = next(k for k in state["callbacks"] if "ElapsedTime" in k)
    assert 0.0 <= state["callbacks"][key]["time_elapsed"]["train"] < 60.0
    state["callbacks"][key]["time_elapsed"]["train"] = 750.0  # as if the first part had trained 12.5 minutes
    torch.save(state, ckpt)
    _, trainer = _fit(tmp_path / "second", ckpt_path=str(ckpt))
    clock = next(c for c in trainer.callbacks if isinstance(c, ElapsedTime))
    assert 12.5 <= clock.minutes() < 13.0
