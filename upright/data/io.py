"""Reading panoramas from disk with errors that name the file and the problem."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp", ".exr", ".hdr", ".pfm")
# Real equirectangular files are often a pixel or two off 2:1.
ASPECT_TOLERANCE = 0.01
MIN_HEIGHT = 8


class PanoramaError(ValueError):
    """A file that cannot be used as an ERP panorama; the message names the file and the problem."""


def read_pixels(path: str | Path) -> np.ndarray:
    """Decode an image file as it is stored: H×W (gray), H×W×3 (RGB) or H×W×4 (RGBA), uint8, uint16 or float32.

    Only OpenCV's channel order is undone (BGR → RGB); the bit depth, alpha and gray are kept, so that the
    upright image can be written in the file's own pixel format (:func:`upright.geometry.correct_array`).
    """
    path = Path(path)
    if not path.is_file():
        raise PanoramaError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise PanoramaError(f"{path}: empty file")
    data = np.fromfile(str(path), dtype=np.uint8)  # also reads paths cv2.imread cannot (non-ASCII)
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED | cv2.IMREAD_IGNORE_ORIENTATION)
    if image is None:
        raise PanoramaError(f"{path}: unreadable or corrupt image")
    if image.dtype == np.float64:
        image = image.astype(np.float32)
    if image.dtype not in (np.uint8, np.uint16, np.float32):
        raise PanoramaError(f"{path}: unsupported pixel type {image.dtype}")
    if image.ndim == 3 and image.shape[2] == 1:
        return image[..., 0]
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)  # CMYK JPEGs are already BGR from the decoder
    if image.ndim == 3 and image.shape[2] == 4:
        return cv2.cvtColor(image, cv2.COLOR_BGRA2RGBA)
    if image.ndim != 2:
        raise PanoramaError(f"{path}: unsupported channel count {image.shape[2]}")
    return image


#: formats whose float pixels are linear scene radiance (not display values in [0, 1])
LINEAR_SUFFIXES = (".hdr", ".exr", ".pfm")


def display_view(radiance: np.ndarray, percentile: float = 99.0) -> np.ndarray:
    """Display values in [0, 1] of linear radiance (float H×W[×C]): exposed so that the ``percentile`` of its
    brightest channel maps to 1, then sRGB-encoded, as a camera would have stored the scene. An HDR panorama's
    sky is often tens of times brighter than 1; clipped as it is, the methods would see a white image."""
    radiance = np.nan_to_num(np.asarray(radiance, dtype=np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    peak = radiance.max(axis=-1) if radiance.ndim == 3 else radiance
    scale = float(np.percentile(peak, percentile))
    linear = np.clip(radiance / scale if scale > 0 else radiance, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1 / 2.4) - 0.055)


def to_rgb_uint8(image: np.ndarray, name: str, *, linear: bool = False) -> np.ndarray:
    """What the methods read: uint8 H×W×3 RGB from H×W, H×W×1|3|4 pixels (RGB order) of any integer or float
    type. 16-bit is scaled by 1/257, float clipped to [0, 1] (with ``linear``, the float pixels of an HDR format,
    :data:`LINEAR_SUFFIXES`: exposed and sRGB-encoded first, :func:`display_view`), gray repeated, alpha dropped;
    ``name`` (the file) is named in the error of an unusable array."""
    image = np.asarray(image)
    if linear and image.dtype.kind == "f":
        colour = image[..., :3] if image.ndim == 3 and image.shape[2] == 4 else image  # alpha is no radiance
        image = display_view(colour)
    if image.dtype == np.uint16:
        image = (image.astype(np.float32) / 257.0 + 0.5).astype(np.uint8)
    elif image.dtype.kind == "f":
        image = (np.clip(image, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    elif image.dtype == np.bool_ or image.dtype.kind not in "ui":
        raise PanoramaError(f"{name}: unsupported pixel type {image.dtype}")
    elif image.dtype != np.uint8:
        image = np.clip(image, 0, 255).astype(np.uint8)
    if image.ndim == 2:
        image = image[..., None]
    if image.ndim != 3 or image.shape[2] not in (1, 3, 4):
        raise PanoramaError(f"{name}: expected an H×W×3 RGB array, got shape {image.shape}")
    if image.shape[2] == 1:
        return np.repeat(image, 3, axis=2)
    if image.shape[2] == 4:
        return np.ascontiguousarray(image[..., :3])
    return image


def rgb_view(pixels: np.ndarray, path: str | Path) -> np.ndarray:
    """:func:`to_rgb_uint8` of the pixels :func:`read_pixels` decoded from ``path``: linear radiance where the
    format holds it (:data:`LINEAR_SUFFIXES`)."""
    return to_rgb_uint8(pixels, str(path), linear=Path(path).suffix.lower() in LINEAR_SUFFIXES)


def read_rgb(path: str | Path) -> np.ndarray:
    """Decode any image file into uint8 H×W×3 RGB: grayscale, RGBA, 16-bit and float images are converted (HDR
    radiance exposed and sRGB-encoded: :func:`rgb_view`)."""
    return rgb_view(read_pixels(path), path)


def check_panorama_shape(path: str | Path, height: int, width: int) -> None:
    """Raise :class:`PanoramaError` unless an h×w image is a usable 2:1 ERP panorama."""
    if height < MIN_HEIGHT:
        raise PanoramaError(f"{path}: image is {width}×{height}, too small (at least {2 * MIN_HEIGHT}×{MIN_HEIGHT})")
    if abs(width - 2 * height) > ASPECT_TOLERANCE * width:
        raise PanoramaError(f"{path}: image is {width}×{height}, not a 2:1 equirectangular panorama")


def resize_panorama(image: np.ndarray, height: int) -> np.ndarray:
    """Resize an RGB panorama (H×W×3) to height × 2·height (area averaging when shrinking)."""
    if image.shape[0] == height and image.shape[1] == 2 * height:
        return image
    shrink = image.shape[0] > height
    return cv2.resize(image, (2 * height, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def load_panorama(path: str | Path, height: int | None = None) -> np.ndarray:
    """Read an ERP panorama as uint8 H×2H×3 RGB, optionally resized to ``height``."""
    image = read_rgb(path)
    check_panorama_shape(path, image.shape[0], image.shape[1])
    return resize_panorama(image, height) if height is not None else image


def expand_roots(spec: str | Path) -> list[Path]:
    """The folders ``spec`` names: comma-separated paths, each of which may be a glob pattern (``*``, ``?``,
    ``[``) matching folders, e.g. ``../shared/data/real_panoramas_train*`` for every trainable set, present and
    future. Sorted within a pattern; raises FileNotFoundError naming a pattern that matches no folder."""
    roots: list[Path] = []
    for part in [p.strip() for p in str(spec).split(",") if p.strip()]:
        path = Path(part).expanduser()
        if not any(ch in part for ch in "*?["):
            roots.append(path)
            continue
        anchor = Path(path.anchor) if path.is_absolute() else Path()
        matched = sorted(p for p in anchor.glob(str(path.relative_to(anchor))) if p.is_dir())
        if not matched:
            raise FileNotFoundError(f"{part}: no folder matches this pattern")
        roots += matched
    if not roots:
        raise ValueError(f"{spec!r} names no folder")
    return roots


def find_images(root: str | Path) -> list[Path]:
    """All image files under ``root`` (recursively), sorted; raises if ``root`` holds none."""
    root = Path(root).expanduser()
    if not root.exists():
        raise FileNotFoundError(f"{root}: no such directory")
    if root.is_file():
        return [root]
    files = sorted(p for p in root.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file())
    if not files:
        raise FileNotFoundError(f"{root}: no images ({', '.join(IMAGE_SUFFIXES)}) found")
    return files


#: which part of a k-fold split a :func:`cross_validation_files` call keeps
FOLD_KEEPS = ("train", "held_out")


def check_fold(folds: int, fold: int) -> None:
    """Refuse a fold that is not one of ``folds`` (≥ 2) folds."""
    if folds < 2:
        raise ValueError(f"cross-validation needs at least 2 folds, got {folds}")
    if not 0 <= fold < folds:
        raise ValueError(f"fold {fold} is not one of the {folds} folds (0 … {folds - 1})")


def cross_validation_folds(files: list[Path], folds: int) -> list[int]:
    """The fold (0 … ``folds`` − 1) of each file for k-fold cross-validation over one folder.

    The files are ranked by the SHA-1 of their name (stem) and dealt out in turn, so the folds differ in size by
    at most one, do not depend on the order the files were listed in, and are the same on every machine; a
    name keeps its fold when other files are added only if their ranks fall after it.
    """
    import hashlib

    if folds < 2:
        raise ValueError(f"cross-validation needs at least 2 folds, got {folds}")
    rank = sorted(range(len(files)), key=lambda i: (hashlib.sha1(files[i].stem.encode()).hexdigest(), str(files[i])))
    fold = [0] * len(files)
    for position, i in enumerate(rank):
        fold[i] = position % folds
    return fold


def cross_validation_files(files: list[Path], folds: int, fold: int, keep: str = "train") -> list[Path]:
    """The files of fold ``fold`` of ``folds`` (``keep="held_out"``) or every other file (``keep="train"``),
    in their given order (:func:`cross_validation_folds`)."""
    check_fold(folds, fold)
    if keep not in FOLD_KEEPS:
        raise ValueError(f"keep={keep!r}: choose one of {FOLD_KEEPS}")
    assigned = cross_validation_folds(files, folds)
    return [f for f, k in zip(files, assigned, strict=True) if (k == fold) == (keep == "held_out")]
