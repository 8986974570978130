"""Tilt sampling: fresh continuous tilts for training, deterministic ones for validation and test.

Angles are degrees, [pitch, roll]. The default range is ±90° per angle, uniform and independent, as in
the paper. Evaluation tilts depend only on (seed, index), so every method and every run is scored on the
same tilts; they are written to a manifest CSV in the run directory.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

MANIFEST_FIELDS = ("index", "source", "pitch", "roll")


@dataclass(frozen=True)
class TiltSampler:
    """Draws (pitch, roll) in degrees, uniform in [−max_pitch, max_pitch] × [−max_roll, max_roll].

    Args:
        max_pitch: half-range of pitch in degrees (0–90).
        max_roll: half-range of roll in degrees (0–90).
        integer: integer degrees, uniform over {−max, …, max} (the authors' lists use integers); rounding a
            continuous draw would give the end values half the mass of the others.
        seed: ``None`` draws fresh tilts from torch's (per-worker seeded) RNG on every call; an int makes the
            tilt of sample ``index`` a pure function of (seed, index).
    """

    max_pitch: float = 90.0
    max_roll: float = 90.0
    integer: bool = False
    seed: int | None = None

    def __post_init__(self) -> None:
        for name in ("max_pitch", "max_roll"):
            value = getattr(self, name)
            if not 0.0 <= value <= 90.0:
                raise ValueError(f"TiltSampler.{name} must lie in [0, 90] degrees, got {value}")

    @property
    def fixed(self) -> bool:
        return self.seed is not None

    def __call__(self, index: int) -> tuple[float, float]:
        if self.seed is None:
            u = torch.rand(2, dtype=torch.float64).numpy()
        else:
            u = np.random.default_rng([self.seed, index]).random(2)
        if self.integer:  # uniform over the 2·floor(max) + 1 integers
            pitch, roll = (
                float(np.floor(v * (2 * int(m) + 1)) - int(m))
                for v, m in zip(u, (self.max_pitch, self.max_roll), strict=True)
            )
            return pitch, roll
        pitch = (2.0 * u[0] - 1.0) * self.max_pitch
        roll = (2.0 * u[1] - 1.0) * self.max_roll
        return float(pitch), float(roll)


def write_manifest(path: str | Path, rows: Iterable[tuple[int, str, float, float]]) -> Path:
    """Write (index, source, pitch, roll) rows to a CSV manifest; refuses to overwrite a different one."""
    path = Path(path)
    lines = [MANIFEST_FIELDS, *[(i, s, f"{p:.6f}", f"{r:.6f}") for i, s, p, r in rows]]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as handle:
        csv.writer(handle).writerows(lines)
    if path.exists() and path.read_bytes() != tmp.read_bytes():
        tmp.unlink()
        raise FileExistsError(f"{path} exists with different tilts; use a new run directory")
    tmp.replace(path)
    return path


def read_manifest(path: str | Path) -> list[tuple[int, str, float, float]]:
    """Read a manifest written by :func:`write_manifest`."""
    path = Path(path)
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        if tuple(reader.fieldnames or ()) != MANIFEST_FIELDS:
            raise ValueError(f"{path}: not a tilt manifest (columns {reader.fieldnames}, want {MANIFEST_FIELDS})")
        return [(int(r["index"]), r["source"], float(r["pitch"]), float(r["roll"])) for r in reader]
