"""What every upright method returns: an :class:`Estimate` per panorama, and the :class:`Method` interface."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from upright.geometry import rotation_matrix_double, up_vector_to_angles
from upright.methods.names import DECLINED  # noqa: F401  (re-exported: its old home)


@dataclass
class Estimate:
    """One method's answer for one tilted panorama.

    Attributes:
        up: ``(3,)`` unit vector R·ẑ, where the world's up direction appears in the tilted camera, or ``None``
            when the method declined (the line method without evidence).
        confidence: calibrated probability in [0, 1] that ``up`` is within 5° of the truth (see
            :mod:`upright.methods.calibration`); 0 for a declined estimate.
        sigma_deg: the expected (median) error of ``up`` in degrees; what a hybrid uses to size its search.
        source: the evidence behind the answer: ``network``, ``manhattan`` (vertical lines), ``horizon``,
            ``prior`` (a hybrid that fell back to its prior), ``identity`` (the do-nothing baseline) or
            ``declined``.
        pitch, roll: degrees with ``up == up_vector(pitch, roll)`` (NaN when declined).
        generated: the network's generated upright panorama (uint8 H×W×3, ``lut`` mode), else ``None``.
        extra: method-specific numbers for reports (e.g. the ensemble spread).
    """

    up: np.ndarray | None
    confidence: float = 0.0
    sigma_deg: float = math.nan
    source: str = "network"
    pitch: float = math.nan
    roll: float = math.nan
    generated: np.ndarray | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def answered(self) -> bool:
        return self.up is not None

    @classmethod
    def from_up(cls, up: np.ndarray, **kwargs: Any) -> Estimate:
        """An estimate of a unit up vector; pitch and roll derived from it."""
        up = np.asarray(up, dtype=np.float64)
        up = up / np.linalg.norm(up)
        pitch, roll = up_vector_to_angles(torch.as_tensor(up)).tolist()
        return cls(up=up, pitch=float(pitch), roll=float(roll), **kwargs)

    @classmethod
    def from_angles(cls, pitch: float, roll: float, **kwargs: Any) -> Estimate:
        """An estimate of (pitch, roll), degrees."""
        up = rotation_matrix_double(pitch, roll)[:, 2]
        return cls(up=up, pitch=float(pitch), roll=float(roll), **kwargs)

    @classmethod
    def declined(cls, **kwargs: Any) -> Estimate:
        return cls(up=None, confidence=0.0, source="declined", **kwargs)


class Method:
    """An upright method: tilted uint8 H×2H×3 RGB panoramas in, one :class:`Estimate` each out.

    Subclasses: :class:`~upright.methods.NetworkMethod`, :class:`~upright.methods.LineMethod`,
    :class:`~upright.methods.HybridMethod`; each is built from ``conf/method/*.yaml`` by ``_target_``.
    """

    #: short name in reports and ``predictions.jsonl``
    name: str = "method"
    #: the network behind the method (``None`` for training-free methods)
    network: torch.nn.Module | None = None

    def estimate(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        raise NotImplementedError

    def to(self, device: str | torch.device) -> Method:
        """Move the method's network (if any) to a device; returns self."""
        return self
