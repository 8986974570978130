"""Training-free (``vp``) and hybrid (network prior + line refinement) methods as LightningModules, so that
``eval.py method=vp|hybrid|network`` scores all three on the same tilts with the same metrics."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import lightning as L
import torch
import torch.nn.functional as F
from torch import Tensor

from upright.classical.vp import VPConfig, estimate_up, refine_with_prior
from upright.geometry import erp_to_cube
from upright.lit import sample_ids, write_predictions
from upright.metrics import AngleMetrics

METHODS = ("vp", "hybrid")


class LineMethodSystem(L.LightningModule):
    """Scores :func:`~upright.classical.estimate_up` (``vp``) or :func:`~upright.classical.refine_with_prior`
    over a network's estimate (``hybrid``) on the test split.

    Keys: ``test/coverage`` (fraction answered; declined samples are left out of the angle metrics) and the
    DESIGN.md §6 angle keys of the answered samples. Hybrid always answers (it falls back to the prior);
    ``test/fallback`` is the fraction where it did.

    Args:
        method: ``vp`` or ``hybrid``.
        prior: the network system giving the prior (hybrid only).
        window_deg: hybrid search radius around the prior, degrees.
        vp: :class:`VPConfig` overrides.
    """

    def __init__(
        self, method: str, prior: L.LightningModule | None = None, window_deg: float = 10.0, vp: dict | None = None
    ) -> None:
        super().__init__()
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        if method == "hybrid" and prior is None:
            raise ValueError("method=hybrid needs a network prior (ckpt_path=PATH)")
        self.method, self.prior, self.window_deg = method, prior, float(window_deg)
        self.config = VPConfig(**(vp or {}))
        self.angle_metrics = AngleMetrics(prefix="test")
        self.register_buffer("answered", torch.zeros((), dtype=torch.long), persistent=False)
        self.register_buffer("fallbacks", torch.zeros((), dtype=torch.long), persistent=False)
        self.register_buffer("seen", torch.zeros((), dtype=torch.long), persistent=False)

    def test_step(self, batch: dict, batch_idx: int) -> None:
        erp = batch["erp"].float().cpu()
        priors = None
        if self.prior is not None:
            with torch.no_grad():
                priors = self._prior_angles(batch["erp"].float()).cpu()
        predictions, targets = [], []
        ids = sample_ids(batch)
        for k in range(erp.shape[0]):
            result: Any
            if priors is None:
                result = estimate_up(erp[k], config=self.config)
            else:
                p, r = priors[k].tolist()
                result = refine_with_prior(erp[k], p, r, window_deg=self.window_deg, config=self.config)
                self.fallbacks += int(result.fallback)
            self.seen += 1
            if result is None:
                continue
            self.answered += 1
            self._test_samples.append(ids[k])
            predictions.append([result.pitch, result.roll])
            targets.append(batch["angles"][k].tolist())
        if predictions:
            self.angle_metrics.update(torch.tensor(predictions), torch.tensor(targets))

    def _prior_angles(self, erp: Tensor) -> Tensor:
        """The network's estimate, at the network's own input size (the lines use the full-size image)."""
        height = int(self.prior.hparams.network.get("img_height") or erp.shape[-2])
        if erp.shape[-2] != height:
            erp = F.interpolate(erp, size=(height, 2 * height), mode="area")
        return self.prior(erp, erp_to_cube(erp, height // 2))["angles"].float()

    def on_test_epoch_start(self) -> None:
        self._test_samples: list[tuple[int, str]] = []

    def on_test_epoch_end(self) -> None:
        if self.angle_metrics.update_count and self.trainer is not None and self.trainer.is_global_zero:
            path = Path(self.trainer.default_root_dir) / "predictions_test.csv"
            write_predictions(path, self._test_samples, self.angle_metrics.per_sample())
        values: dict[str, Tensor] = {"test/coverage": self.answered.float() / self.seen.clamp_min(1)}
        if self.method == "hybrid":
            values["test/fallback"] = self.fallbacks.float() / self.seen.clamp_min(1)
        if self.angle_metrics.update_count:
            values.update(self.angle_metrics.compute())
        self.angle_metrics.reset()
        self.log_dict({k: v.float() for k, v in values.items()})
