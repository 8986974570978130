"""The sky/ground boundary as evidence of the up direction (open landscapes, where straight lines are few).

With a prior up vector (a network's estimate), the panorama is corrected by the prior to nearly upright, the
sky/ground boundary is found in every column as the row that best splits a bright, blue, smooth sky from the
ground below (a step fit of a per-pixel "skyness"), the boundary points are lifted back to directions of the
tilted camera, and a plane ``n·d = c`` is fitted to them robustly: its normal ``n`` is the up direction and
``c = sin e`` absorbs a constant elevation ``e`` of a distant tree line or ridge above the true horizon. The
candidate declines (``None``) unless the boundary is found in most columns, is a clean step, and lies on one
such circle within a fraction of a degree — a skyline of hills or buildings does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from upright.geometry import correct, erp_directions, rotation_matrix, up_vector_to_angles


@dataclass(frozen=True)
class SkylineConfig:
    """Settings of :func:`skyline_up` (angles in degrees).

    Args:
        height: working ERP height of the corrected panorama.
        search_deg: the boundary is searched between +search_deg and −search_deg/2 of latitude.
        min_step: least skyness contrast (sky minus ground, in [0, 1] units) of a column's boundary.
        min_coverage: least fraction of columns with a boundary.
        max_rms_deg: largest RMS distance of the boundary points from the fitted circle.
        max_elevation_deg: largest elevation of that circle above (or below) the horizon.
    """

    height: int = 256
    search_deg: float = 40.0
    min_step: float = 0.12
    min_coverage: float = 0.6
    max_rms_deg: float = 0.6
    max_elevation_deg: float = 8.0


@dataclass
class SkylineResult:
    """A sky/ground boundary circle: ``up`` (3,) unit normal in the tilted camera, its fit quality."""

    up: np.ndarray
    coverage: float
    rms_deg: float
    elevation_deg: float
    points: int

    @property
    def support(self) -> float:
        """Arc length (radians) of the fitted circle that the boundary covers, the analogue of a line candidate's
        inlier length."""
        return float(self.coverage * 2.0 * math.pi * math.cos(math.radians(self.elevation_deg)))

    @property
    def strength(self) -> float:
        """In [0, 1]: coverage × closeness of the fit (1 at a perfect circle, 0 at ``max_rms_deg``)."""
        return float(self.coverage * max(0.0, 1.0 - self.rms_deg / 1.0))


def _skyness(rgb: np.ndarray) -> np.ndarray:
    """Per-pixel sky score in [0, 1]: bright and blue-ish (H×W×3 float in [0, 1] → H×W)."""
    luminance = rgb @ np.array([0.299, 0.587, 0.114])
    blue = np.clip(rgb[..., 2] - rgb[..., 0], -1.0, 1.0)
    return np.clip(0.6 * luminance + 0.4 * (0.5 + blue), 0.0, 1.0)


def _boundary_rows(score: np.ndarray, rows: slice, min_step: float) -> tuple[np.ndarray, np.ndarray]:
    """(row of the best sky-above/ground-below split per column (−1 where none), its contrast)."""
    s = score[rows]  # h×W
    h = s.shape[0]
    cum = np.cumsum(s, axis=0)
    total = cum[-1]
    k = np.arange(1, h)[:, None]  # split after row k−1: above = rows [0, k), below = [k, h)
    above = cum[:-1] / k
    below = (total - cum[:-1]) / (h - k)
    contrast = above - below
    best = np.argmax(contrast * np.sqrt(k * (h - k) / h**2), axis=0)
    step = contrast[best, np.arange(s.shape[1])]
    found = step >= min_step
    return np.where(found, best + 1 + rows.start, -1), step


def skyline_up(image: np.ndarray, prior_up: np.ndarray, config: SkylineConfig | None = None) -> SkylineResult | None:
    """The up direction of a tilted panorama from its sky/ground boundary, or ``None`` when it is not a clean,
    nearly level circle. ``image``: uint8 H×2H×3 RGB; ``prior_up``: unit (3,) up vector of the prior."""
    config = config or SkylineConfig()
    h = config.height
    prior_up = np.asarray(prior_up, dtype=np.float64)
    pitch, roll = up_vector_to_angles(torch.as_tensor(prior_up / np.linalg.norm(prior_up))).tolist()
    tilted = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)[None].float().div_(255.0)
    tilted = torch.nn.functional.interpolate(tilted, size=(h, 2 * h), mode="area")
    upright = correct(tilted, pitch, roll)[0].clamp_(0, 1).permute(1, 2, 0).numpy().astype(np.float64)
    lat_top = int(round((90.0 - config.search_deg) / 180.0 * h))
    lat_bottom = int(round((90.0 + config.search_deg / 2) / 180.0 * h))
    rows, _ = _boundary_rows(_skyness(upright), slice(lat_top, lat_bottom), config.min_step)
    columns = np.flatnonzero(rows >= 0)
    coverage = columns.size / rows.size
    if coverage < config.min_coverage:
        return None
    # boundary between rows r−1 and r: latitude of the pixel edge, directions in the corrected frame
    dirs = erp_directions(h, 2 * h, dtype=torch.float64).numpy()
    lat = np.pi / 2 - rows[columns] / h * np.pi
    lon = dirs[0, columns, :2]
    lon = np.arctan2(lon[:, 1], lon[:, 0])
    points = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=1)
    r0 = rotation_matrix(pitch, roll).double().numpy()
    points = points @ r0.T  # upright(d) = tilted(R0·d): the boundary's directions in the tilted camera
    normal, _, rms = _fit_circle(points)
    if normal is None:
        return None
    normal = normal if normal @ prior_up >= 0 else -normal
    offset = float(np.median(points @ normal))
    elevation = math.degrees(math.asin(np.clip(offset, -1.0, 1.0)))
    if rms > config.max_rms_deg or abs(elevation) > config.max_elevation_deg:
        return None
    return SkylineResult(normal, float(coverage), float(rms), float(elevation), int(columns.size))


def _fit_circle(points: np.ndarray, iterations: int = 6) -> tuple[np.ndarray | None, float, float]:
    """Robust plane n·d = c through unit points (N×3): (n, c, RMS angular residual in degrees of the inliers)."""
    if points.shape[0] < 10:
        return None, 0.0, math.inf
    weights = np.ones(points.shape[0])
    normal, offset = None, 0.0
    for _ in range(iterations):
        centre = (weights[:, None] * points).sum(0) / weights.sum()
        spread = ((points - centre) * weights[:, None]).T @ (points - centre)
        values, vectors = np.linalg.eigh(spread)
        normal = vectors[:, 0]
        offset = float(centre @ normal)
        residual = np.degrees(np.abs(points @ normal - offset))
        scale = max(1.4826 * float(np.median(residual)), 0.05)
        weights = 1.0 / (1.0 + (residual / (2.0 * scale)) ** 2)
    inliers = residual < 3.0 * max(1.4826 * float(np.median(residual)), 0.05)
    rms = float(np.sqrt(np.mean(residual[inliers] ** 2))) if inliers.any() else math.inf
    return normal, offset, rms
