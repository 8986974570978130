"""The on-device batch transform: upright batches → network inputs and targets (docs/conventions.md §2).

One batched grid per output (tilt, cubemap, LUT), all through :mod:`upright.geometry`.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from upright.data.artefacts import CameraArtefacts
from upright.data.corruptions import (
    gaussian_noise,
    mosaic_occlusion,
    photometric_jitter,
    upright_splice,
    yaw_and_flip,
)
from upright.geometry import erp_to_cube, tilt, upright_lut


@dataclass
class Augmentation:
    """Label-free augmentations of the UPRIGHT image, applied before tilting (training only).

    Args:
        yaw: random circular shift (rotation about the vertical axis).
        flip: probability of a horizontal mirror.
        brightness, contrast, saturation: photometric jitter amplitudes.
        splice: probability that a span of 15–50 % of the longitudes, or a polar cap beyond ±10–50° latitude,
            is replaced by the same pixels of another upright image of the batch
            (:func:`upright.data.corruptions.upright_splice`; still upright, so the label is unchanged).
    """

    yaw: bool = True
    flip: float = 0.5
    brightness: float = 0.2
    contrast: float = 0.2
    saturation: float = 0.2
    splice: float = 0.0


@dataclass
class Corruption:
    """The paper's robustness corruptions (Tables VIII/IX), on the tilted input or the upright image.

    Args:
        noise_std: Gaussian noise σ (0 = off).
        mosaic_size: side of the mosaic-occluded square in pixels (0 = off).
        mosaic_block: mosaic cell size in pixels (the paper uses 10).
        stage: ``tilted`` (what the network sees; the robustness evaluation, applied to every split, seeded
            per (seed, sample index) so that every method sees the same corruption) or ``upright`` (a training
            augmentation of the upright image: training batches only, freshly drawn every time).
        seed: seed of the ``tilted`` corruption generator (evaluation corruptions are reproducible).
    """

    noise_std: float = 0.0
    mosaic_size: int = 0
    mosaic_block: int = 10
    stage: str = "tilted"
    seed: int = 0

    def __post_init__(self) -> None:
        if self.stage not in ("tilted", "upright"):
            raise ValueError(f"Corruption.stage must be 'tilted' or 'upright', got {self.stage!r}")

    @property
    def active(self) -> bool:
        return self.noise_std > 0 or self.mosaic_size > 0


def to_float(images: Tensor) -> Tensor:
    """uint8 → float32 in [0, 1]; float images pass through."""
    return images.float().div_(255.0) if images.dtype == torch.uint8 else images.float()


class BatchTransform:
    """Turn a collated batch of upright panoramas into ``erp``, ``cube``, ``lut``, ``angles``, ``upright``.

    Args:
        face: cube face width (default: H/2).
        augmentation: label-free augmentations, applied when called with ``train=True``.
        corruption: robustness corruptions (``stage="tilted"``: every split, seeded; ``"upright"``: training
            only, fresh).
        artefacts: camera artefacts on the tilted image, applied when called with ``train=True``.

    The batch may already hold ``erp`` (and ``lut``): the authors' precomputed tilted images; then only
    the cubemap is computed.
    """

    def __init__(
        self,
        face: int | None = None,
        augmentation: Augmentation | None = None,
        corruption: Corruption | None = None,
        artefacts: CameraArtefacts | None = None,
    ) -> None:
        self.face = face
        self.augmentation = augmentation or Augmentation()
        self.corruption = corruption or Corruption()
        self.artefacts = artefacts or CameraArtefacts()

    def _corrupt(self, images: Tensor, indices: Tensor | None) -> Tensor:
        """Corrupt each sample with a generator seeded by (seed, sample index): independent of batching."""
        c = self.corruption
        if c.stage == "upright":  # a training augmentation: fresh noise every time
            image = mosaic_occlusion(images, c.mosaic_size, c.mosaic_block)
            return gaussian_noise(image, c.noise_std)
        out = []
        for k in range(images.shape[0]):
            index = int(indices[k]) if indices is not None else k
            generator = torch.Generator().manual_seed(c.seed * 1_000_003 + index)
            image = mosaic_occlusion(images[k : k + 1], c.mosaic_size, c.mosaic_block, generator)
            out.append(gaussian_noise(image, c.noise_std, generator))
        return torch.cat(out)

    def __call__(self, batch: dict, train: bool = False) -> dict:
        upright = batch["upright"]
        augment = train and "erp" not in batch
        a = self.augmentation
        if augment and (a.yaw or a.flip > 0):
            upright = yaw_and_flip(upright, a.yaw, a.flip)  # column permutations: cheapest on uint8
        if augment and a.splice > 0:
            upright = upright_splice(upright, a.splice)
        fresh = upright is not batch["upright"] or upright.dtype == torch.uint8
        upright = to_float(upright)
        angles = batch["angles"].to(upright.device, torch.float32)
        if augment:
            upright = photometric_jitter(upright, a.brightness, a.contrast, a.saturation, inplace=fresh)
        if augment and self.corruption.active and self.corruption.stage == "upright":
            upright = self._corrupt(upright, None)
        h, w = upright.shape[-2:]
        if "erp" in batch:
            erp = to_float(batch["erp"])
            lut = batch["lut"].to(upright.device, torch.float32)
        else:
            erp = tilt(upright, angles[:, 0], angles[:, 1])
            lut = upright_lut(angles[:, 0], angles[:, 1], h, w)
            if augment and self.artefacts.active:
                erp = self.artefacts(erp)
        if self.corruption.active and self.corruption.stage == "tilted":
            erp = self._corrupt(erp, batch.get("index"))
        out = {k: v for k, v in batch.items() if k not in ("upright", "angles", "erp", "lut")}
        out.update(
            erp=erp.contiguous(),
            cube=erp_to_cube(erp, self.face or h // 2),
            lut=lut.contiguous(),
            angles=angles,
            upright=upright,
        )
        return out
