"""Datasets of upright panoramas, tilt sampling and the on-device batch transform (docs/conventions.md §2)."""

from upright.data.datasets import (
    FolderPanoramas,
    MixedPanoramas,
    PanoramaDataset,
    SplitListPanoramas,
    SyntheticPanoramas,
    read_split,
)
from upright.data.io import PanoramaError, find_images, load_panorama, read_rgb
from upright.data.official import load_official_lut, official_lut_angles, official_lut_rotation
from upright.data.tilts import TiltSampler, read_manifest, write_manifest
from upright.data.transforms import Augmentation, BatchTransform, Corruption

# The DataModule imports Lightning: loaded on first use so that inference code (upright.api) stays light.
_LAZY = {"PanoramaDataModule": "upright.data.datamodule", "manifest_rows": "upright.data.datamodule"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'upright.data' has no attribute {name!r}")


__all__ = [
    "Augmentation",
    "BatchTransform",
    "Corruption",
    "FolderPanoramas",
    "MixedPanoramas",
    "PanoramaDataModule",
    "PanoramaDataset",
    "PanoramaError",
    "SplitListPanoramas",
    "SyntheticPanoramas",
    "TiltSampler",
    "find_images",
    "load_official_lut",
    "load_panorama",
    "manifest_rows",
    "official_lut_angles",
    "official_lut_rotation",
    "read_manifest",
    "read_rgb",
    "read_split",
    "write_manifest",
]
