"""Straight line segments of an ERP panorama, lifted to great circles on the unit sphere.

The ERP image is resampled into a cubemap (``upright.geometry.erp_to_cube``: faces F, R, B, L, U, D,
90° pinhole views), line segments are detected on each face (OpenCV LSD when available, else Canny +
probabilistic Hough), and each 2D segment's endpoints are lifted to 3D rays with
``upright.geometry.cube_face_directions``. A straight 3D line projects to a great circle whose unit normal
is ``n = a × b / |a × b|`` for its endpoint rays a, b; every line parallel to a direction v has ``n ⟂ v``.

Face pixel convention: column x, row y, pixel centres at integer coordinates (OpenCV's). A cube face is a
pinhole view, so the (unnormalised) direction of a face point is affine in (x, y); it is interpolated
exactly from the face's pixel directions.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np
import torch
from torch import Tensor

from upright.geometry import cube_face_directions, erp_to_cube

__all__ = ["Segments", "detect_face_segments", "erp_gray", "extract_segments", "has_lsd", "lift_face_points"]


@dataclass(frozen=True)
class Segments:
    """Line segments on the sphere.

    Attributes:
        a: ``M×3`` unit ray of the first endpoint (tilted-camera frame of docs/conventions.md §1).
        b: ``M×3`` unit ray of the second endpoint.
        normals: ``M×3`` unit normals of the segments' great circles.
        lengths: ``M`` angular lengths, radians.
        face: ``M`` index of the cube face each segment was found on (F, R, B, L, U, D = 0..5).
    """

    a: np.ndarray
    b: np.ndarray
    normals: np.ndarray
    lengths: np.ndarray
    face: np.ndarray

    def __len__(self) -> int:
        return int(self.lengths.shape[0])


@functools.lru_cache(maxsize=1)
def has_lsd() -> bool:
    """Whether this OpenCV build provides the LSD line segment detector."""
    try:
        detector = cv2.createLineSegmentDetector(cv2.LSD_REFINE_STD)
        detector.detect(np.zeros((8, 8), np.uint8))
        return True
    except (cv2.error, AttributeError):
        return False


def erp_gray(erp: np.ndarray | Tensor, height: int) -> np.ndarray:
    """Grey-level float32 ERP in [0, 1], resized to ``height×2·height`` (area interpolation when shrinking).

    Accepts uint8 or float (in [0, 1]) images as numpy ``H×W×3`` / ``H×W`` or torch ``3×H×W`` / ``1×3×H×W``
    / ``H×W``.
    """
    if isinstance(erp, Tensor):
        t = erp.detach().cpu()
        if t.ndim == 4:
            if t.shape[0] != 1:
                raise ValueError(f"classical: expected one panorama, got a batch of shape {tuple(t.shape)}")
            t = t[0]
        if t.ndim == 3:
            if t.shape[0] not in (1, 3):
                raise ValueError(f"classical: tensor panorama must be C×H×W with C in (1, 3), got {tuple(t.shape)}")
            t = t.permute(1, 2, 0)
        image = t.numpy()
    else:
        image = np.asarray(erp)
    if image.ndim == 3 and image.shape[-1] == 1:
        image = image[..., 0]
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[-1] != 3):
        raise ValueError(f"classical: panorama must be H×W×3, H×W or C×H×W, got shape {image.shape}")
    h, w = image.shape[:2]
    if w != 2 * h:
        raise ValueError(f"classical: ERP panorama must be 2:1 (W == 2H), got H×W = {h}×{w}")
    scale = 1.0 / 255.0 if image.dtype == np.uint8 else 1.0
    image = image.astype(np.float32) * scale
    if image.ndim == 3:
        image = image @ np.array([0.299, 0.587, 0.114], np.float32)
    if h != height:
        interp = cv2.INTER_AREA if h > height else cv2.INTER_LINEAR
        image = cv2.resize(image, (2 * height, height), interpolation=interp)
    return np.ascontiguousarray(np.clip(image, 0.0, 1.0), dtype=np.float32)


def _detect_lsd(image: np.ndarray) -> np.ndarray:
    detector = cv2.createLineSegmentDetector(cv2.LSD_REFINE_STD)
    lines = detector.detect(image)[0]
    return np.zeros((0, 4), np.float64) if lines is None else lines.reshape(-1, 4).astype(np.float64)


def _detect_hough(image: np.ndarray, min_length: float) -> np.ndarray:
    edges = cv2.Canny(cv2.GaussianBlur(image, (3, 3), 0), 40, 120)
    lines = cv2.HoughLinesP(edges, 1, np.pi / 720, threshold=20, minLineLength=int(min_length), maxLineGap=2)
    return np.zeros((0, 4), np.float64) if lines is None else lines.reshape(-1, 4).astype(np.float64)


def detect_face_segments(image: np.ndarray, *, min_length: float, detector: str = "auto") -> np.ndarray:
    """Line segments ``K×4`` (x1, y1, x2, y2; pixel centres at integers) of one uint8 face of ≥ `min_length` px.

    Args:
        image: ``F×F`` uint8 grey face.
        min_length: shortest segment kept, pixels.
        detector: ``"lsd"``, ``"hough"`` (Canny + probabilistic Hough) or ``"auto"`` (LSD when available).
    """
    if detector not in ("auto", "lsd", "hough"):
        raise ValueError(f"classical: detector must be 'auto', 'lsd' or 'hough', got {detector!r}")
    use_lsd = detector == "lsd" or (detector == "auto" and has_lsd())
    lines = _detect_lsd(image) if use_lsd else _detect_hough(image, min_length)
    if lines.shape[0]:
        length = np.hypot(lines[:, 2] - lines[:, 0], lines[:, 3] - lines[:, 1])
        lines = lines[length >= min_length]
    return lines


@functools.lru_cache(maxsize=8)
def _face_affine(face: int) -> np.ndarray:
    """``6×3×3`` per face: columns (origin, d/dx, d/dy) so that dir(x, y) = o + x·dx + y·dy (exact: pinhole)."""
    d = cube_face_directions(face, dtype=torch.float64).numpy()  # 6×F×F×3, pixel (row, col)
    origin = d[:, 0, 0]
    dx = d[:, 0, 1] - origin  # one column to the right
    dy = d[:, 1, 0] - origin  # one row down
    return np.stack([origin, dx, dy], -1)


def lift_face_points(face_index: np.ndarray, x: np.ndarray, y: np.ndarray, face: int) -> np.ndarray:
    """Unit 3D rays ``M×3`` of face points (face index, column x, row y) of a cubemap with `face` px faces."""
    affine = _face_affine(int(face))[face_index]  # M×3×3
    rays = affine[..., 0] + x[:, None] * affine[..., 1] + y[:, None] * affine[..., 2]
    return rays / np.linalg.norm(rays, axis=-1, keepdims=True)


def extract_segments(
    gray: np.ndarray, *, face: int = 256, min_length: float = 15.0, detector: str = "auto", border: float = 1.0
) -> Segments:
    """Detect line segments on the cube faces of a grey ERP and lift them to great circles.

    Args:
        gray: ``H×2H`` float32 grey ERP in [0, 1] (see :func:`erp_gray`).
        face: cube face width in pixels.
        min_length: shortest segment kept, face pixels.
        detector: see :func:`detect_face_segments`.
        border: segments with both endpoints within this many pixels of the same face edge are dropped
            (they trace the seam between faces, not the scene).
    """
    erp = torch.from_numpy(gray)[None, None]  # 1×1×H×W
    with torch.no_grad():
        faces = erp_to_cube(erp, face)[0, :, 0].numpy()  # 6×F×F
    faces = np.clip(faces * 255.0 + 0.5, 0, 255).astype(np.uint8)
    chunks, index = [], []
    for k in range(6):
        lines = detect_face_segments(faces[k], min_length=min_length, detector=detector)
        if lines.shape[0]:
            lo, hi = border, face - 1 - border
            xs, ys = lines[:, [0, 2]], lines[:, [1, 3]]
            seam = ((xs <= lo).all(1) | (xs >= hi).all(1)) | ((ys <= lo).all(1) | (ys >= hi).all(1))
            lines = lines[~seam]
        chunks.append(lines)
        index.append(np.full(lines.shape[0], k, np.int64))
    lines = np.concatenate(chunks) if chunks else np.zeros((0, 4))
    face_index = np.concatenate(index) if index else np.zeros(0, np.int64)
    a = lift_face_points(face_index, lines[:, 0], lines[:, 1], face)
    b = lift_face_points(face_index, lines[:, 2], lines[:, 3], face)
    cross = np.cross(a, b)
    norm = np.linalg.norm(cross, axis=-1)
    keep = norm > 1e-9
    a, b, cross, norm, face_index = a[keep], b[keep], cross[keep], norm[keep], face_index[keep]
    lengths = np.arctan2(norm, (a * b).sum(-1))
    return Segments(a=a, b=b, normals=cross / norm[:, None], lengths=lengths, face=face_index)
