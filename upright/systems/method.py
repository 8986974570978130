"""The evaluation system: any :class:`~upright.methods.base.Method` as a LightningModule (the sibling of the
training system :class:`upright.systems.network.NetworkSystem`), so that ``python eval.py method=…`` scores the
network, the line method and the hybrid on the same tilts with the same metrics (and under DDP).

Keys (``test/…``):

* the angle keys of :class:`upright.metrics.AngleMetrics` over ALL samples — a declined sample counts as a
  miss under every error (180°; never as a stand-in answer);
* the same keys under ``test/answered/…`` over the answered samples only;
* ``test/coverage`` (fraction answered), ``test/fallback`` (hybrid: fraction where the prior was kept),
  ``test/confidence`` (mean confidence);
* ``test/image/{nrmse,nmae,psnr,ssim}`` of :class:`upright.metrics.ImageMetrics`: the tilted panorama
  corrected by the estimated angles (left as it is where the method declined) against the upright one, so
  every method, the identity baseline included, is scored on the images as the networks are.

Per-sample ``predictions_test.csv`` (answered samples) and ``estimates_test.csv`` (every sample: source,
confidence, expected error, error) are written to the run directory by rank 0, with every rank's samples,
each sample once (the metrics too: ``ids`` dedupe DDP's padding).
"""

from __future__ import annotations

import csv
from pathlib import Path

import lightning as L
import numpy as np
import torch
from torch import Tensor
from torchmetrics import SumMetric

from upright.geometry import correct
from upright.methods.base import Method
from upright.metrics import AngleMetrics, ImageMetrics
from upright.metrics.functional import up_vector_error
from upright.metrics.records import gather_samples, sample_ids, unique_samples, write_predictions

ESTIMATE_FIELDS = ("index", "source", "evidence", "confidence", "sigma_deg", "score", "up_error")


def to_uint8_images(erp: Tensor) -> list[np.ndarray]:
    """B×3×H×W float [0, 1] → B uint8 H×W×3 RGB arrays (what a method reads from a file)."""
    array = erp.detach().float().clamp(0, 1).mul(255.0).round_().to(torch.uint8).permute(0, 2, 3, 1).cpu().numpy()
    return list(array)


class MethodSystem(L.LightningModule):
    """Scores one method on the test split.

    Args:
        method: the method (e.g. built from ``upright/conf/method/*.yaml`` by :func:`upright.methods.build_method`).
    """

    def __init__(self, method: Method) -> None:
        super().__init__()
        self.method = method
        self.all_metrics = AngleMetrics(prefix="test")
        self.answered_metrics = AngleMetrics(prefix="test/answered")
        self.image_metrics = ImageMetrics(prefix="test")
        # torchmetrics states: summed / concatenated across DDP ranks before compute
        self.seen, self.answered, self.fallbacks, self.confidence = SumMetric(), SumMetric(), SumMetric(), SumMetric()
        self._rows: list[list[object]] = []
        self._answered_ids: list[tuple[int, str]] = []

    def on_test_epoch_start(self) -> None:
        self._rows, self._answered_ids = [], []

    def test_step(self, batch: dict, batch_idx: int) -> None:
        estimates = self.method.estimate(to_uint8_images(batch["erp"]))
        target = batch["angles"].detach().double().cpu()
        ids = sample_ids(batch)
        preds, answered = [], []
        for k, estimate in enumerate(estimates):
            if estimate.answered:
                preds.append([estimate.pitch, estimate.roll])
                answered.append(k)
            else:  # no answer: a miss under every error
                preds.append([float("nan"), float("nan")])
        pred = torch.tensor(preds, dtype=torch.float64)
        index = torch.tensor([i for i, _ in ids], dtype=torch.int64)
        self.all_metrics.update(pred, target, index)
        self.image_metrics.update(self.corrected(batch["erp"], pred, answered), batch["upright"])
        if answered:
            self.answered_metrics.update(pred[answered], target[answered], index[answered])
            self._answered_ids += [ids[k] for k in answered]
        errors = up_vector_error(pred, target).tolist()
        for k, estimate in enumerate(estimates):
            self._rows.append(
                [
                    ids[k][0],
                    ids[k][1],
                    estimate.source,
                    f"{estimate.confidence:.4f}",
                    f"{estimate.sigma_deg:.3f}",
                    f"{float(estimate.extra.get('score', float('nan'))):.4f}",
                    f"{errors[k]:.4f}" if estimate.answered else "",
                ]
            )
        n = len(estimates)
        self.seen.update(torch.tensor(float(n)))
        self.answered.update(torch.tensor(float(len(answered))))
        self.fallbacks.update(torch.tensor(float(sum(e.source == "prior" for e in estimates))))
        self.confidence.update(torch.tensor(float(sum(e.confidence for e in estimates))))

    @staticmethod
    def corrected(tilted: Tensor, pred: Tensor, answered: list[int]) -> Tensor:
        """``tilted`` (B×3×H×W) corrected by ``pred`` (B×2 degrees) where answered, else unchanged."""
        angles = torch.zeros(tilted.shape[0], 2, dtype=tilted.dtype, device=tilted.device)
        if answered:
            angles[answered] = pred[answered].to(angles)
        return correct(tilted, angles[:, 0], angles[:, 1]).clamp(0, 1)

    def on_test_epoch_end(self) -> None:
        seen = self.seen.compute().clamp_min(1.0)
        values: dict[str, Tensor] = {
            "test/coverage": self.answered.compute() / seen,
            "test/confidence": self.confidence.compute() / seen,
        }
        if getattr(self.method, "name", "") == "hybrid":
            values["test/fallback"] = self.fallbacks.compute() / seen
        values.update(self.all_metrics.compute())
        values.update(self.answered_metrics.compute())
        values.update(self.image_metrics.compute())
        if self.trainer is not None:
            # every rank takes part in the gathers; rank 0 writes the samples of all ranks, each once
            answered_ids = unique_samples(gather_samples(self._answered_ids))
            rows = unique_samples(gather_samples(self._rows))
            with self.answered_metrics.sync_context(should_sync=self.trainer.world_size > 1):
                per_sample = self.answered_metrics.per_sample()
            if self.trainer.is_global_zero:
                root = Path(self.trainer.default_root_dir)
                if len(answered_ids) == len(per_sample["pred"]):
                    write_predictions(root / "predictions_test.csv", answered_ids, per_sample)
                with (root / "estimates_test.csv").open("w", newline="") as handle:
                    writer = csv.writer(handle)
                    writer.writerow(ESTIMATE_FIELDS)
                    writer.writerows(rows)
        metrics = (self.all_metrics, self.answered_metrics, self.image_metrics)
        for metric in (*metrics, self.seen, self.answered, self.fallbacks, self.confidence):
            metric.reset()
        self.log_dict({k: v.float() for k, v in values.items()}, sync_dist=False)
