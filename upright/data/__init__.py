"""Datasets of upright panoramas, tilt sampling and the on-device batch transform (DESIGN.md §2)."""

from upright.data.datamodule import PanoramaDataModule, manifest_rows
from upright.data.datasets import (
    FolderPanoramas,
    PanoramaDataset,
    SplitListPanoramas,
    SyntheticPanoramas,
    read_split,
)
from upright.data.io import PanoramaError, find_images, load_panorama, read_rgb
from upright.data.official import load_official_lut, official_lut_angles, official_lut_rotation
from upright.data.tilts import TiltSampler, read_manifest, write_manifest
from upright.data.transforms import Augmentation, BatchTransform, Corruption

__all__ = [
    "Augmentation",
    "BatchTransform",
    "Corruption",
    "FolderPanoramas",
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
