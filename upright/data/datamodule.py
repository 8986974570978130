"""LightningDataModule: datasets of upright panoramas + the on-device batch transform."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import lightning as L
from torch.utils.data import DataLoader, Dataset

from upright.data.artefacts import CameraArtefacts
from upright.data.tilts import TiltSampler, write_manifest
from upright.data.transforms import Augmentation, BatchTransform, Corruption

DatasetFactory = Callable[..., Dataset]


class PanoramaDataModule(L.LightningDataModule):
    """Upright panoramas in, tilted network inputs and targets out (``on_after_batch_transfer``).

    Args:
        train, val, test: dataset factories (Hydra ``_partial_`` nodes) called with ``height=`` and
            ``tilts=``; ``None`` disables that split.
        height: ERP height of the network input (width 2·height, cube face height/2).
        batch_size: training batch size; ``eval_batch_size`` for val/test (default: the same).
        num_workers: loader worker processes.
        tilt: range of the training tilts (``max_pitch``, ``max_roll``, ``integer``), fresh every step.
        eval_tilt: range of the val/test tilts (default: as ``tilt``), fixed by ``val_seed``/``test_seed``.
        augmentation: :class:`Augmentation` fields (training only).
        corruption: :class:`Corruption` fields (robustness evaluation).
        artefacts: :class:`upright.data.artefacts.CameraArtefacts` fields (training only).
        manifest_dir: where ``tilts_val.csv`` / ``tilts_test.csv`` are written (the run directory).
        source: where the data lives (``root``, ``list_dir``, ``mode``, ...): not used here, it is what the
            split factories interpolate, so that ``data.source.root=/path`` sets every split at once.
    """

    def __init__(
        self,
        train: DatasetFactory | None = None,
        val: DatasetFactory | None = None,
        test: DatasetFactory | None = None,
        height: int = 64,
        batch_size: int = 16,
        eval_batch_size: int | None = None,
        num_workers: int = 0,
        tilt: Mapping[str, Any] | None = None,
        eval_tilt: Mapping[str, Any] | None = None,
        val_seed: int = 1,
        test_seed: int = 2,
        augmentation: Mapping[str, Any] | None = None,
        corruption: Mapping[str, Any] | None = None,
        manifest_dir: str | None = None,
        pin_memory: bool = False,
        source: Mapping[str, Any] | None = None,
        artefacts: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__()
        if height % 2:
            raise ValueError(f"data.height must be even (cube face = height/2), got {height}")
        self.factories = {"train": train, "val": val, "test": test}
        self.height, self.batch_size = int(height), int(batch_size)
        self.eval_batch_size = int(eval_batch_size or batch_size)
        self.num_workers, self.pin_memory = int(num_workers), pin_memory
        tilt = dict(tilt or {})
        self.tilts = {
            "train": TiltSampler(**tilt),
            "val": TiltSampler(**{**tilt, **dict(eval_tilt or {}), "seed": val_seed}),
            "test": TiltSampler(**{**tilt, **dict(eval_tilt or {}), "seed": test_seed}),
        }
        self.transform = BatchTransform(
            augmentation=Augmentation(**dict(augmentation or {})),
            corruption=Corruption(**dict(corruption or {})),
            artefacts=CameraArtefacts(**dict(artefacts or {})),
        )
        self.manifest_dir = manifest_dir
        self.source = dict(source or {})
        self.datasets: dict[str, Dataset] = {}

    def build(self, split: str) -> Dataset | None:
        """Build (once) and return the dataset of one split; writes its tilt manifest for val/test."""
        if split not in self.datasets and self.factories[split] is not None:
            dataset = self.factories[split](height=self.height, tilts=self.tilts[split])
            if hasattr(dataset, "preload"):
                dataset.preload()
            self.datasets[split] = dataset
            if split != "train" and self.manifest_dir is not None:
                write_manifest(Path(self.manifest_dir) / f"tilts_{split}.csv", manifest_rows(dataset))
        return self.datasets.get(split)

    def setup(self, stage: str | None = None) -> None:
        splits = {"fit": ("train", "val"), "validate": ("val",), "test": ("test",)}.get(
            stage or "", ("train", "val", "test")
        )
        for split in splits:
            self.build(split)

    def _loader(self, split: str, shuffle: bool) -> DataLoader:
        dataset = self.build(split)
        if dataset is None:
            raise ValueError(f"data.{split} is not configured")
        sampler = None
        trainer = self.trainer
        if split == "test" and trainer is not None and trainer.world_size > 1:
            # each test sample once over the ranks (Lightning's DistributedSampler pads with repeats)
            from lightning.pytorch.overrides.distributed import UnrepeatedDistributedSampler

            sampler = UnrepeatedDistributedSampler(
                dataset, num_replicas=trainer.world_size, rank=trainer.global_rank, shuffle=False
            )
        return DataLoader(
            dataset,
            batch_size=self.batch_size if split == "train" else self.eval_batch_size,
            shuffle=shuffle,
            sampler=sampler,
            drop_last=shuffle and len(dataset) >= self.batch_size,
            num_workers=self.num_workers,
            pin_memory=self.pin_memory,
            persistent_workers=self.num_workers > 0,
        )

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", shuffle=True)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val", shuffle=False)

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", shuffle=False)

    def on_after_batch_transfer(self, batch: dict, dataloader_idx: int) -> dict:
        training = self.trainer is not None and self.trainer.training
        return self.transform(batch, train=training)


def manifest_rows(dataset: Dataset) -> list[tuple[int, str, float, float]]:
    """(index, source, pitch, roll) of every sample of an evaluation dataset, without decoding images."""
    return [(i, dataset.source(i), *dataset.angles(i)) for i in range(len(dataset))]
