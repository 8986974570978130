"""Small Lightning callbacks of the suite."""

from __future__ import annotations

import math

import lightning as L
from lightning.pytorch.callbacks import Timer


class ElapsedTime(Timer):
    """Lightning's :class:`~lightning.pytorch.callbacks.Timer` without a limit (it never stops a run; the
    trainer's ``max_time`` does), logging ``time/train_minutes`` (wall-clock minutes of training; a resumed
    run counts the minutes before the resume, which the Timer keeps in the checkpoint) with every validation,
    so that dashboards and the README can plot accuracy against training time, not only against steps."""

    def __init__(self) -> None:
        super().__init__(duration=None, verbose=False)

    def minutes(self) -> float:
        """Training minutes so far, those before a resume included."""
        return self.time_elapsed("train") / 60.0

    def on_validation_epoch_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self.start_time("train") is not None and not trainer.sanity_checking:
            pl_module.log("time/train_minutes", self.minutes())


class CosineToEnd(L.Callback):
    """Cosine learning-rate decay over the whole run, measured in wall-clock time when the trainer has a
    ``max_time`` (so a time-budgeted run anneals fully however fast the machine is), else in steps.

    The learning rate of every parameter group goes from its initial value (after a linear warm-up over the
    first ``warmup`` fraction) to ``min_lr_ratio`` times it at the end.

    Args:
        warmup: fraction of the run spent warming up linearly from ``min_lr_ratio``.
        min_lr_ratio: final (and initial) learning rate as a fraction of the configured one.
    """

    def __init__(self, warmup: float = 0.03, min_lr_ratio: float = 0.01) -> None:
        if not 0.0 <= warmup < 1.0 or not 0.0 <= min_lr_ratio <= 1.0:
            raise ValueError(
                f"CosineToEnd: need 0 <= warmup < 1 and 0 <= min_lr_ratio <= 1, got {warmup}, {min_lr_ratio}"
            )
        self.warmup, self.min_lr_ratio = warmup, min_lr_ratio
        self._base: list[float] = []

    def _fraction(self, trainer: L.Trainer) -> float:
        # the trainer's max_time Timer (an ElapsedTime, a Timer without a limit, has no time remaining)
        timer = next(
            (c for c in trainer.callbacks if isinstance(c, Timer) and c.time_remaining("train") is not None), None
        )
        if timer is not None:
            elapsed, remaining = timer.time_elapsed("train"), timer.time_remaining("train")
            return elapsed / max(elapsed + remaining, 1e-9)
        return trainer.global_step / max(trainer.estimated_stepping_batches, 1)

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        # The configured rates, read before a resumed run restores the optimiser: its saved ``lr`` is the decayed
        # rate of the step it stopped at, and scaling that again would shrink the rest of the schedule.
        self._base = [group["lr"] for opt in trainer.optimizers for group in opt.param_groups]

    def on_train_batch_start(self, trainer: L.Trainer, pl_module: L.LightningModule, batch: object, idx: int) -> None:
        f = min(max(self._fraction(trainer), 0.0), 1.0)
        if f < self.warmup:
            scale = self.min_lr_ratio + (1.0 - self.min_lr_ratio) * f / self.warmup
        else:
            progress = (f - self.warmup) / (1.0 - self.warmup)
            scale = self.min_lr_ratio + (1.0 - self.min_lr_ratio) * 0.5 * (1.0 + math.cos(math.pi * progress))
        groups = [group for opt in trainer.optimizers for group in opt.param_groups]
        for group, base in zip(groups, self._base, strict=True):
            group["lr"] = base * scale
