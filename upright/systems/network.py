"""The training system: the LightningModule around a network — losses, metrics, optimiser, sample images.

Its hyper-parameters are plain data (dicts of numbers and strings), from which it rebuilds the network and
the loss, so ``NetworkSystem.load_from_checkpoint(path)`` works without Hydra. Its sibling
:class:`upright.systems.method.MethodSystem` scores a built method (``python eval.py method=…``).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from enum import Enum
from pathlib import Path
from typing import Any

import lightning as L
import numpy as np
import torch
from torch import Tensor

from upright.geometry import correct, sample_directions, up_vector_to_angles
from upright.losses import UprightLoss
from upright.metrics import FID, AngleMetrics, ImageMetrics, LPIPSMetric
from upright.metrics.records import gather_samples, sample_ids, unique_samples, write_predictions
from upright.models import build_network

log = logging.getLogger(__name__)
SPLITS = ("val", "test")
#: the one pass's keys logged as ``test/single/<key>`` beside an ensembled test (``test_ensemble`` > 1)
SINGLE_KEYS = ("up/median", "up/mean", "up/acc@2", "up/acc@5", "angle/median", "angle/acc@5")


def plain(value: Any) -> Any:
    """OmegaConf containers (and nested mappings/sequences) → plain Python data."""
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf

        if isinstance(value, DictConfig | ListConfig):
            return OmegaConf.to_container(value, resolve=True, enum_to_str=True)
    except ImportError:  # pragma: no cover - omegaconf is a dependency
        pass
    if isinstance(value, Enum):
        return value.name
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


class NetworkSystem(L.LightningModule):
    """Multi-task upright estimation: network, Eq. 16 loss, docs/conventions.md §6 metrics per split, optimiser.

    Args:
        network: keyword arguments of :func:`upright.models.build_network` (``preset``, ``variant``,
            ``alignment`` and switches).
        loss: keyword arguments of :class:`upright.losses.UprightLoss`.
        optimizer: a ``_target_`` mapping (e.g. ``{"_target_": "torch.optim.Adam", "lr": 1e-4}``), finished
            with the parameters in :meth:`configure_optimizers`.
        scheduler: optional ``_target_`` mapping of an LR scheduler (stepped per ``scheduler_interval``).
        metrics: options of the metric objects: ``fid_weights`` (local FID Inception weights),
            ``lpips_path`` (local LPIPS weights), ``nrmse_normalise`` (``gt`` or ``pred``), ``decimals``.
        sample_every_n_val_steps: save a tilted / predicted / ground-truth image strip every N validation
            batches (0 disables).
        num_samples: images per strip.
        test_ensemble: K > 1 scores the test split's angles as ``upright predict`` answers by default: rotation
            ensembling over K exact copies (:class:`upright.methods.NetworkMethod`, no refinement), so ``test/*``
            holds that answer's metrics and ``test/single/*`` the headline keys (:data:`SINGLE_KEYS`) of the one
            pass; 1 (the default, the paper's protocol) scores the one pass. Validation is always one pass.
    """

    def __init__(
        self,
        network: Mapping[str, Any] | None = None,
        loss: Mapping[str, Any] | None = None,
        optimizer: Mapping[str, Any] | None = None,
        scheduler: Mapping[str, Any] | None = None,
        scheduler_interval: str = "epoch",
        metrics: Mapping[str, Any] | None = None,
        sample_every_n_val_steps: int = 50,
        num_samples: int = 4,
        test_ensemble: int = 1,
    ) -> None:
        super().__init__()
        network, loss = plain(network or {}), plain(loss or {})
        optimizer = plain(optimizer or {"_target_": "torch.optim.Adam", "lr": 1e-4})
        scheduler, metrics = plain(scheduler), plain(metrics or {})
        self.save_hyperparameters(
            {
                "network": network,
                "loss": loss,
                "optimizer": optimizer,
                "scheduler": scheduler,
                "scheduler_interval": scheduler_interval,
                "metrics": metrics,
                "sample_every_n_val_steps": sample_every_n_val_steps,
                "num_samples": num_samples,
                "test_ensemble": int(test_ensemble),
            }
        )
        if test_ensemble < 1:
            raise ValueError(f"test_ensemble must be at least 1, got {test_ensemble}")
        # None means "the preset's default" (typed config schema, upright/config.py).
        self.net = build_network(**{k: v for k, v in network.items() if v is not None})
        self.criterion = UprightLoss(**loss)
        self.angle_metrics = torch.nn.ModuleDict(
            {s: AngleMetrics(prefix=s, decimals=metrics.get("decimals")) for s in SPLITS}
        )
        self.image_metrics = torch.nn.ModuleDict(
            {s: ImageMetrics(prefix=s, normalise=metrics.get("nrmse_normalise", "gt")) for s in SPLITS}
        )
        # FID / LPIPS are built only for the test split (they are slow) and only with local weights.
        self.fid = FID(prefix="test", weights_path=metrics.get("fid_weights"))
        self.lpips = LPIPSMetric(prefix="test", path=metrics.get("lpips_path"))
        if test_ensemble > 1:  # the one pass beside the ensemble's answer: overall errors only
            self.single_metrics = AngleMetrics(prefix="test/single", ranges=(), decimals=metrics.get("decimals"))

    # -- forward ----------------------------------------------------------------------------------------
    def forward(self, erp: Tensor, cube: Tensor) -> dict[str, Tensor]:
        return self.net(erp, cube)

    # -- steps ------------------------------------------------------------------------------------------
    def training_step(self, batch: dict, batch_idx: int) -> Tensor:
        outputs = self(batch["erp"], batch["cube"])
        terms = self.criterion(outputs, batch)
        size = batch["erp"].shape[0]
        self.log_dict({f"train/loss/{k}": v.detach() for k, v in terms.items()}, batch_size=size)
        self.log("train/loss", terms["total"].detach(), prog_bar=True, batch_size=size)
        return terms["total"]

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "val")

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._evaluate(batch, batch_idx, "test")

    def predict_step(self, batch: dict, batch_idx: int) -> dict[str, Tensor]:
        return self(batch["erp"], batch["cube"])

    def _evaluate(self, batch: dict, batch_idx: int, split: str) -> None:
        outputs = self(batch["erp"], batch["cube"])
        terms = self.criterion(outputs, batch)
        size = batch["erp"].shape[0]
        self.log_dict({f"{split}/loss/{k}": v for k, v in terms.items()}, batch_size=size)
        self.log(f"{split}/loss", terms["total"], prog_bar=split == "val", batch_size=size)
        if "angles" in outputs:
            answer = outputs["angles"].float()
            if split == "test" and self.hparams.test_ensemble > 1:
                self.single_metrics.update(answer, batch["angles"], batch.get("index"))
                answer = self._ensemble_angles(batch["erp"])
            self.angle_metrics[split].update(answer, batch["angles"], batch.get("index"))
            if split == "test":
                self._test_samples += sample_ids(batch)
        generated = self.upright_image(batch["erp"], outputs)
        if "lut" in outputs:
            self.image_metrics[split].update(generated, batch["upright"])
            if split == "test":
                self.fid.update(generated, batch["upright"])
                self.lpips.update(generated, batch["upright"])
        every = self.hparams.sample_every_n_val_steps
        if split == "val" and every and batch_idx % every == 0:
            self._save_samples(batch, generated, batch_idx)

    def _ensemble_angles(self, erp: Tensor) -> Tensor:
        """B×2 (pitch, roll) of the rotation ensemble over ``test_ensemble`` exact copies of ``erp``."""
        ups, _ = self._test_method.ensemble_up(erp)
        return up_vector_to_angles(torch.as_tensor(ups)).to(erp.device, torch.float32)

    @staticmethod
    def upright_image(tilted: Tensor, outputs: Mapping[str, Tensor]) -> Tensor:
        """The generated upright image: LUT resampling when the LUT head exists, else angle compensation."""
        if "lut" in outputs:
            return sample_directions(tilted, outputs["lut"].to(tilted.dtype)).clamp(0, 1)
        angles = outputs["angles"].to(tilted.dtype)
        return correct(tilted, angles[:, 0], angles[:, 1]).clamp(0, 1)

    # -- epoch ends -------------------------------------------------------------------------------------
    def on_validation_epoch_end(self) -> None:
        self._log_metrics("val")

    def on_test_epoch_start(self) -> None:
        self._test_samples: list[tuple[int, str]] = []
        if self.hparams.test_ensemble > 1:  # built once per test; it wraps self.net, so it sees these weights
            from upright.methods.network import NetworkMethod

            self._test_method = NetworkMethod(network=self.net, ensemble=self.hparams.test_ensemble, device=self.device)

    def on_test_epoch_end(self) -> None:
        metric = self.angle_metrics["test"]
        if self.trainer is not None:
            # Every rank takes part in the gathers; rank 0 writes the samples of all ranks.
            samples = unique_samples(gather_samples(self._test_samples))  # each sample once, as the metric
            with metric.sync_context(should_sync=self.trainer.world_size > 1):
                per_sample = metric.per_sample()
            if self.trainer.is_global_zero and len(samples) == len(per_sample["pred"]) and samples:
                write_predictions(Path(self.trainer.default_root_dir) / "predictions_test.csv", samples, per_sample)
        self._log_metrics("test")

    def _log_metrics(self, split: str) -> None:
        values: dict[str, Tensor] = {}
        metrics = [self.angle_metrics[split], self.image_metrics[split]]
        if split == "test":
            metrics += [self.fid, self.lpips]
        for metric in metrics:
            if metric.update_count:
                values.update(metric.compute())
            metric.reset()
        single = getattr(self, "single_metrics", None)
        if split == "test" and single is not None and single.update_count:
            values.update({k: v for k, v in single.compute().items() if k.split("/", 2)[-1] in SINGLE_KEYS})
            single.reset()
        if values:
            self.log_dict({k: v.float() for k, v in values.items()}, sync_dist=False)

    # -- optimiser --------------------------------------------------------------------------------------
    def configure_optimizers(self) -> Any:
        from hydra.utils import instantiate

        optimizer = instantiate(self.hparams.optimizer, params=self.parameters())
        if not self.hparams.scheduler:
            return optimizer
        scheduler = instantiate(self.hparams.scheduler, optimizer=optimizer)
        return {
            "optimizer": optimizer,
            "lr_scheduler": {"scheduler": scheduler, "interval": self.hparams.scheduler_interval},
        }

    # -- samples ----------------------------------------------------------------------------------------
    def _save_samples(self, batch: dict, generated: Tensor, batch_idx: int) -> None:
        if self.trainer is None or self.trainer.sanity_checking or not self.trainer.is_global_zero:
            return
        n = min(self.hparams.num_samples, generated.shape[0])
        rows = [torch.cat([batch["erp"][k], generated[k], batch["upright"][k]], dim=2) for k in range(n)]
        strip = (torch.cat(rows, dim=1).clamp(0, 1).permute(1, 2, 0).float().cpu().numpy() * 255).astype(np.uint8)
        root = Path(self.trainer.default_root_dir) / "samples"
        root.mkdir(parents=True, exist_ok=True)
        path = root / f"epoch{self.current_epoch:03d}_step{self.global_step:07d}_batch{batch_idx:04d}.jpg"
        import cv2

        cv2.imwrite(str(path), cv2.cvtColor(strip, cv2.COLOR_RGB2BGR))
        for logger in self.loggers:
            if hasattr(logger, "log_image"):  # W&B
                logger.log_image(key="val/samples", images=[strip], caption=["tilted | predicted | ground truth"])


#: the name of earlier versions (``upright.lit.UprightSystem``; recorded run configs use it)
UprightSystem = NetworkSystem
