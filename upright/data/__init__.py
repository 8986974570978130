"""Datasets of upright panoramas, tilt sampling and the on-device batch transform (docs/conventions.md §2)."""

from upright.lazy import lazy_attributes

# Loaded on first use: the DataModule imports Lightning and the datasets torch, while upright.data.io needs
# neither, so inference code (upright.api) and 'upright predict --help' stay light.
_LAZY = {
    **dict.fromkeys(
        (
            "FolderPanoramas",
            "MixedPanoramas",
            "PanoramaDataset",
            "SplitListPanoramas",
            "SyntheticPanoramas",
            "read_split",
        ),
        "upright.data.datasets",
    ),
    **dict.fromkeys(
        ("PanoramaError", "find_images", "load_panorama", "read_pixels", "read_rgb", "to_rgb_uint8"), "upright.data.io"
    ),
    **dict.fromkeys(("load_official_lut", "official_lut_angles", "official_lut_rotation"), "upright.data.official"),
    **dict.fromkeys(("TiltSampler", "read_manifest", "write_manifest"), "upright.data.tilts"),
    **dict.fromkeys(("Augmentation", "BatchTransform", "Corruption"), "upright.data.transforms"),
    **dict.fromkeys(("PanoramaDataModule", "manifest_rows"), "upright.data.datamodule"),
}


__getattr__, __dir__ = lazy_attributes(globals(), _LAZY)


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
    "read_pixels",
    "read_rgb",
    "read_split",
    "to_rgb_uint8",
    "write_manifest",
]
