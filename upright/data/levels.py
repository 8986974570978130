"""Levelling training labels: the residual tilt of "upright" panoramas that are not quite level.

A folder of upright panoramas is trained on as if every file were level: its label is the tilt we apply. Consumer
360° cameras level their files to a degree or two (some series carry a fixed offset of one camera mount), and a
network trained on such files learns that noise. The line method reads the residual tilt of a file
reproducibly: on the untilted file and on tilted copies of it, mapped back to the file's own frame, its
readings agree to about 0.4° where they differ from "level" by 1.3–2° on consumer captures (measured in
``sweeps/results/levelling/``).

:func:`estimate_level` reads one file's residual (pitch, roll): the line method (:func:`upright.classical.estimate_up`)
on the file and on copies tilted by :data:`PROBE_TILTS`, every reading rotated back into the file's frame; it
answers only when every reading is confident and all of them agree. :func:`estimate_levels` does a folder
tree and ``upright level ROOT --out FILE`` writes the result as JSON; :class:`upright.data.FolderPanoramas`
``levels=FILE`` then trains on :func:`levelled` images, each file rotated once by its residual before anything
else (files without an entry are used as they are).

Angles follow ``upright.geometry``: a file with residual (p, r) is what a camera tilted by (p, r) sees, so the
world's up appears at ``up_vector(p, r)`` in it and ``correct(file, p, r)`` is level.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import torch

from upright.data.io import PanoramaError, expand_roots, find_images, load_panorama, resize_panorama
from upright.geometry import correct, rotation_matrix_double, tilt, up_vector_to_angles

FORMAT = "upright-levels/1"
#: the tilted copies (pitch, roll in degrees) whose readings must agree with the untilted file's
PROBE_TILTS: tuple[tuple[float, float], ...] = ((0.0, 0.0), (12.0, -8.0), (-10.0, 14.0))


@dataclass(frozen=True)
class LevelSettings:
    """When a residual is trusted.

    Args:
        height: ERP height the line method reads the file at.
        min_confidence: every reading's line-method confidence at least this.
        max_spread_deg: every reading within this angle of their mean direction.
        max_residual_deg: residuals beyond this are refused (a wrong axis, or a file that is not meant to be level).
    """

    height: int = 512
    min_confidence: float = 0.5
    max_spread_deg: float = 1.5
    max_residual_deg: float = 6.0


@dataclass(frozen=True)
class Level:
    """A file's residual tilt (degrees, ``upright.geometry`` convention) and the agreement of its readings."""

    pitch: float
    roll: float
    spread_deg: float
    confidence: float


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


def estimate_level(
    image: np.ndarray,
    settings: LevelSettings | None = None,
    probe_tilts: Iterable[tuple[float, float]] = PROBE_TILTS,
) -> Level | None:
    """The residual tilt of one nominally upright panorama (uint8 H×2H×3 RGB), or ``None`` when unsure.

    Each probe (p, r) tilts the file by (p, r), reads its up vector u with the line method and maps it back to the
    file's frame, R(p, r)ᵀ·u; the answer is their normalised mean, declined if any reading is missing or under
    ``min_confidence``, any lies beyond ``max_spread_deg`` of the mean, or the mean beyond ``max_residual_deg``
    of the zenith.
    """
    from upright.classical import estimate_up

    settings = settings or LevelSettings()
    image = resize_panorama(image, settings.height)
    tensor = torch.from_numpy(np.ascontiguousarray(image)).permute(2, 0, 1)[None].double() / 255.0
    readings, confidences = [], []
    for pitch, roll in probe_tilts:
        view = image
        if pitch or roll:
            tilted = tilt(tensor, pitch, roll)[0].permute(1, 2, 0).mul(255.0).round().clamp(0, 255)
            view = tilted.to(torch.uint8).numpy()
        result = estimate_up(view)
        if result is None or result.confidence < settings.min_confidence:
            return None
        back = rotation_matrix_double(pitch, roll)
        readings.append(back.T @ np.asarray(result.up, dtype=np.float64))
        confidences.append(float(result.confidence))
    mean = np.sum(readings, axis=0)
    mean /= np.linalg.norm(mean)
    spread = max(_angle_deg(u, mean) for u in readings)
    if spread > settings.max_spread_deg or _angle_deg(mean, np.array([0.0, 0.0, 1.0])) > settings.max_residual_deg:
        return None
    pitch, roll = up_vector_to_angles(torch.from_numpy(mean)).tolist()
    return Level(float(pitch), float(roll), float(spread), min(confidences))


def level_key(path: Path, folder: Path) -> str:
    """The name of ``path`` in a levels file: ``<folder name>/<path below the folder, without suffix>``."""
    return f"{folder.name}/{path.relative_to(folder).with_suffix('').as_posix()}"


def estimate_levels(
    root: str | Path,
    settings: LevelSettings | None = None,
    progress: Callable[[str, Level | None, str | None], None] | None = None,
) -> dict:
    """:func:`estimate_level` for every image under ``root`` (folders, comma-separated, glob patterns as
    :func:`upright.data.io.expand_roots`); the levels-file document: ``levels`` by key, the ``declined`` keys
    (weak or inconsistent line evidence) and the ``unreadable`` ones with the reader's message, all trained on as
    they are. ``progress(key, level, problem)`` is called per file (``problem``: the message of an unreadable one)."""
    settings = settings or LevelSettings()
    levels: dict[str, dict] = {}
    declined: list[str] = []
    unreadable: dict[str, str] = {}
    for folder in expand_roots(root):
        for path in find_images(folder):
            key, problem, level = level_key(path, folder), None, None
            try:
                level = estimate_level(load_panorama(path, settings.height), settings)
            except PanoramaError as error:
                problem = unreadable[key] = str(error)
            if level is not None:
                levels[key] = asdict(level)
            elif problem is None:
                declined.append(key)
            if progress is not None:
                progress(key, level, problem)
    return {
        "format": FORMAT,
        "settings": asdict(settings),
        "probe_tilts": [list(t) for t in PROBE_TILTS],
        "levels": levels,
        "declined": declined,
        "unreadable": unreadable,
    }


def read_levels(path: str | Path) -> dict[str, tuple[float, float]]:
    """Key → (pitch, roll) residual from a levels file written by ``upright level``; errors name the file."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{path}: no such levels file (write one with 'upright level ROOT --out FILE')"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path}: not a levels file ({error})") from None
    if (
        not isinstance(document, dict)
        or document.get("format") != FORMAT
        or not isinstance(document.get("levels"), dict)
    ):
        raise ValueError(f"{path}: not a levels file (expected format {FORMAT!r} with a 'levels' table)")
    out = {}
    for key, entry in document["levels"].items():
        try:
            pitch, roll = float(entry["pitch"]), float(entry["roll"])
        except (TypeError, KeyError, ValueError):
            raise ValueError(f"{path}: entry {key!r} needs numeric 'pitch' and 'roll'") from None
        if not (math.isfinite(pitch) and math.isfinite(roll) and abs(pitch) <= 90 and abs(roll) <= 90):
            raise ValueError(f"{path}: entry {key!r} has pitch/roll outside ±90°: ({pitch}, {roll})")
        out[key] = (pitch, roll)
    return out


def levelled(image: np.ndarray, pitch: float, roll: float, height: int) -> np.ndarray:
    """``image`` (uint8 H×2H×3) made level — ``correct(image, pitch, roll)`` — at ``height``.

    Resampled at twice ``height`` and area-averaged down, so the one extra interpolation does not blur the
    training image more than its resize already does.
    """
    work = resize_panorama(image, 2 * height)
    tensor = torch.from_numpy(np.ascontiguousarray(work)).permute(2, 0, 1)[None].float()
    level = correct(tensor, pitch, roll)[0].permute(1, 2, 0).round_().clamp_(0, 255).to(torch.uint8).numpy()
    return cv2.resize(level, (2 * height, height), interpolation=cv2.INTER_AREA)
