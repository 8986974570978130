"""Use a trained model: :class:`Corrector` estimates pitch and roll and writes the upright panorama.

    >>> from upright import Corrector
    >>> corrector = Corrector.from_checkpoint("outputs/.../checkpoints/last.ckpt", device="cuda")
    >>> result = corrector.predict("tilted.jpg")          # or an H×2H×3 uint8 RGB array
    >>> result.pitch, result.roll, result.up               # degrees; R·ẑ in the tilted camera
    >>> cv2.imwrite("upright.jpg", cv2.cvtColor(result.image, cv2.COLOR_RGB2BGR))

The network sees the ORIGINAL panorama resized (area interpolation) to its input size ``img_height × 2·img_height``
and its cubemap. In ``mode="angle"`` (default) the original is then corrected by angle compensation at its own,
full resolution (any H×2H, e.g. 4096×8192, in row bands straight into a uint8 image, so at most one float copy of
the input is held); in ``mode="lut"`` the result is the network's generated upright panorama (LUT resampling) at
its native resolution. ``Corrector.vp()`` is the training-free line/vanishing-point method (no checkpoint) and
``method="hybrid"`` refines the network's answer with the line evidence near it.

Checkpoints are read with ``torch.load(weights_only=True)`` (plain data only, no pickled code) and only the
network is rebuilt from their hyper-parameters: no Lightning or Hydra import is needed, so this runs in a ROS
node or a notebook. Angles are degrees in the conventions of docs/conventions.md §1.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from upright.data.io import (
    MIN_HEIGHT,
    PanoramaError,
    check_panorama_shape,
    read_rgb,
    resize_panorama,
    to_rgb_uint8,
)
from upright.geometry import correct_uint8, rotation_matrix_double
from upright.methods.base import Method
from upright.methods.names import DECLINED
from upright.models.checkpoint import describe_network, load_checkpoint, resolve_device

# load_checkpoint, resolve_device and correct_uint8 live in upright.models.checkpoint and upright.geometry; they
# are re-exported here for callers of earlier versions.
__all__ = [
    "METHODS",
    "MODES",
    "Corrector",
    "DeclinedError",
    "Prediction",
    "correct_uint8",
    "describe_network",
    "load_checkpoint",
    "network_input",
    "resolve_device",
]

METHODS = ("network", "vp", "hybrid")
MODES = ("angle", "lut")
# Output pixels per band of the full-resolution correction (as upright.geometry.sphere.MAX_PIXELS_PER_BAND).
BAND_PIXELS = 1 << 22


class DeclinedError(RuntimeError):
    """The training-free method found too little line evidence to answer (not a crash: a per-file error)."""


@dataclass
class Prediction:
    """One corrected panorama.

    Attributes:
        pitch, roll: the estimated tilt of the camera, degrees (docs/conventions.md §1).
        rotation: ``3×3`` R(pitch, roll) = Ry(p)·Rx(r); the upright image is ``upright(d) = tilted(R·d)``.
        up: ``(3,)`` R·ẑ, where the world's up direction appears in the tilted camera.
        image: the upright panorama, uint8 H×W×3 RGB (full input resolution in ``angle`` mode, the network's
            resolution in ``lut`` mode), or ``None`` when not requested.
        seconds: wall-clock time of this prediction (reading, network, correction).
        method: ``network``, ``vp`` or ``hybrid``.
        mode: ``angle`` or ``lut``.
        confidence: the line method's confidence in [0, 1] (``vp``/``hybrid``), else ``None``.
        file: the input path, when the input was a file.
    """

    pitch: float
    roll: float
    rotation: np.ndarray
    up: np.ndarray
    image: np.ndarray | None = None
    seconds: float = 0.0
    method: str = "network"
    mode: str = "angle"
    confidence: float | None = None
    file: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def angles(self) -> tuple[float, float]:
        """(pitch, roll) in degrees."""
        return self.pitch, self.roll

    def to_json(self) -> dict[str, Any]:
        """The ``predictions.jsonl`` record: file, pitch, roll, rotation (3×3), up, seconds (+ confidence)."""
        record: dict[str, Any] = {
            "file": self.file,
            "pitch": round(float(self.pitch), 6),
            "roll": round(float(self.roll), 6),
            "rotation": [[round(float(v), 8) for v in row] for row in np.asarray(self.rotation)],
            "up": [round(float(v), 8) for v in np.asarray(self.up)],
            "seconds": round(float(self.seconds), 4),
        }
        if self.confidence is not None:
            record["confidence"] = round(float(self.confidence), 4)
        record.update(self.extra)
        return record


# -- image helpers -------------------------------------------------------------------------------------------------
def _as_rgb_uint8(image: np.ndarray | Tensor, name: str) -> np.ndarray:
    """An H×W×3 uint8 RGB array from numpy (uint8 / uint16 / float [0, 1], H×W, H×W×1|3|4) or torch (3×H×W)."""
    if isinstance(image, Tensor):
        image = image.detach().cpu()
        if image.ndim == 4 and image.shape[0] == 1:
            image = image[0]
        if image.ndim != 3 or image.shape[0] not in (1, 3):
            raise PanoramaError(f"{name}: a tensor must be 3×H×W (RGB in [0, 1]), got shape {tuple(image.shape)}")
        image = image.expand(3, -1, -1).permute(1, 2, 0).numpy()
    return np.ascontiguousarray(to_rgb_uint8(image, name))


def network_input(image: np.ndarray, height: int) -> np.ndarray:
    """The network's view of a panorama: resized (area when shrinking) to height × 2·height, uint8 RGB."""
    return resize_panorama(image, height)


# -- the corrector -------------------------------------------------------------------------------------------------
class Corrector:
    """Estimate the tilt of 360° panoramas and produce the upright image.

    ``Corrector()`` is the default: the hybrid method (the shipped real-photo network, rotation-ensembled and
    refined, settled by the global line evidence) in ``angle`` mode on the CPU.

    Args:
        method: ``"hybrid"`` (default), ``"network"``, ``"vp"``, or a built :class:`upright.methods.Method`;
            with a ``network`` module, the method built around it.
        network: an :class:`upright.models.UprightNet` (or any module with ``img_height`` whose
            ``forward(erp, cube)`` returns "angles" and/or "lut"); ``None`` = the shipped weights.
        mode: ``angle`` (correct the original at full resolution by the estimated angles) or ``lut`` (the
            network's generated upright panorama at its native resolution).
        device: ``auto``, ``cpu``, ``cuda``, ``cuda:1``, ...
        source: where the network came from (for messages).
        options: fields of the method's network (``checkpoint``, ``ensemble``, ``refine_steps``, ...) or, for
            ``vp``/``hybrid``, ``vp`` (:class:`upright.classical.VPConfig` fields) and ``max_radius_deg``.
    """

    def __init__(
        self,
        network: torch.nn.Module | None = None,
        *,
        method: str | Method = "hybrid",
        mode: str = "angle",
        device: str | torch.device | None = "cpu",
        source: str | None = None,
        **options: Any,
    ) -> None:
        from upright.methods import METHOD_NAMES, build_method, method_config

        if mode not in MODES:
            raise ValueError(f"mode={mode!r}: choose one of {MODES}")
        self.device = resolve_device(device)
        if isinstance(method, str):
            if method not in METHOD_NAMES:
                raise ValueError(f"method={method!r}: choose one of {METHOD_NAMES}")
            if method == "vp" and mode == "lut":
                raise ValueError("mode=lut needs a network with a LUT head; the training-free method vp has none")
            config = method_config(method)
            line_keys = set(method_config("hybrid")) - {"_target_", "prior"}  # vp, max_radius_deg, skyline, ...
            for key in sorted(line_keys & set(options)):
                if key not in config:
                    raise ValueError(f"method={method} takes no {key!r}")
                config[key] = options.pop(key)
            if network is not None:
                from upright.methods import NetworkMethod

                node = config if method == "network" else config["prior"]
                defaults = {k: node[k] for k in ("ensemble", "refine_steps", "batch_size", "readout")}
                net_method = NetworkMethod(
                    network=network, device=self.device, generate=mode == "lut", **{**defaults, **options}
                )
                net_method.source = source or net_method.source
                if method == "network":
                    built: Method = net_method
                else:
                    built = _hybrid(net_method, config)
            elif method == "vp":
                if options:
                    raise ValueError(f"method=vp (training-free) takes no {sorted(options)}")
                built = build_method(config)
            else:
                built = build_method(config, device=str(self.device), generate=mode == "lut" or None, **options)
        else:
            built = method.to(self.device)
        self.method = built
        self.mode = mode
        self.net = getattr(built, "network", None)
        net_method = built if hasattr(built, "img_height") else getattr(built, "prior", None)
        self.img_height = getattr(net_method, "img_height", None)
        self.source = source or getattr(net_method, "source", None)
        if mode == "lut" and not getattr(net_method, "generate", False):
            raise ValueError(f"mode=lut: the network of {self.source or 'this model'} has no LUT head (variant)")

    @classmethod
    def from_checkpoint(
        cls,
        path: str | Path,
        device: str | torch.device | None = "cpu",
        *,
        preset: str | None = None,
        variant: str | None = None,
        method: str = "network",
        **kwargs: Any,
    ) -> Corrector:
        """A corrector around the network of a training checkpoint (``torch.load(weights_only=True)``).

        ``preset`` / ``variant`` are optional expectations (a checkpoint of another one raises ``ValueError``
        naming both); ``kwargs`` go to :class:`Corrector` (``mode``, ``ensemble``, ``refine_steps``, ``vp``, ...).
        """
        net, _ = load_checkpoint(path, preset=preset, variant=variant)
        return cls(net, method=method, device=device, source=str(path), **kwargs)

    @classmethod
    def vp(cls, device: str | torch.device | None = "cpu", **kwargs: Any) -> Corrector:
        """The training-free line / vanishing-point method (no checkpoint); declines weak evidence."""
        return cls(None, method="vp", device=device, **kwargs)

    @property
    def method_name(self) -> str:
        return self.method.name

    # -- public ------------------------------------------------------------------------------------------------
    def load(self, source: str | Path | np.ndarray | Tensor) -> tuple[np.ndarray, str | None]:
        """(uint8 H×W×3 RGB, file name or None) of a path or an array; raises PanoramaError naming the file."""
        if isinstance(source, str | Path):
            image = read_rgb(source)
            name: str | None = str(source)
        else:
            name = None
            image = _as_rgb_uint8(source, "image")
        check_panorama_shape(name or "image", image.shape[0], image.shape[1])
        return image, name

    def predict(self, image: str | Path | np.ndarray | Tensor, *, return_image: bool = True) -> Prediction:
        """Estimate pitch and roll of one panorama (a path, an H×2H×3 RGB array or a 3×H×W tensor) and, with
        ``return_image``, produce the upright image. Raises :class:`PanoramaError` for unusable input and
        :class:`DeclinedError` when ``vp`` finds too little evidence."""
        return self.predict_batch([image], return_image=return_image)[0]

    def predict_batch(
        self, images: Sequence[str | Path | np.ndarray | Tensor], *, return_image: bool = True
    ) -> list[Prediction]:
        """:meth:`predict` for several panoramas, the network run once on the batch (raises on the first bad
        input; the ``upright predict`` command reports per file instead)."""
        start = time.perf_counter()
        loaded = [self.load(image) for image in images]
        arrays = [array for array, _ in loaded]
        predictions = self.predict_arrays(arrays, return_image=return_image)
        seconds = (time.perf_counter() - start) / max(len(images), 1)
        for prediction, (_, name) in zip(predictions, loaded, strict=True):
            prediction.file = name
            prediction.seconds = seconds
        return predictions

    def predict_arrays(self, images: Sequence[np.ndarray], *, return_image: bool = True) -> list[Prediction]:
        """Predictions for uint8 H×W×3 RGB panoramas already loaded (checked 2:1, at least 8 pixels high).

        Raises :class:`DeclinedError` for an image the line method declines; use :meth:`estimate` to handle
        that per image.
        """
        results = []
        for image, estimate in zip(images, self.estimate(images), strict=True):
            if not estimate.answered:
                raise DeclinedError(DECLINED)
            results.append(self.finish(image, estimate, return_image=return_image))
        return results

    def estimate(self, images: Sequence[np.ndarray]) -> list[Any]:
        """One :class:`upright.methods.Estimate` per uint8 RGB panorama (an unanswered one where declined)."""
        for k, image in enumerate(images):
            if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
                raise PanoramaError(f"image {k}: expected uint8 H×W×3 RGB, got {image.dtype} {image.shape}")
            if image.shape[0] < MIN_HEIGHT:
                raise PanoramaError(f"image {k}: {image.shape[1]}×{image.shape[0]} is too small")
        return self.method.estimate(list(images)) if images else []

    def finish(self, image: np.ndarray, estimate: Any, *, return_image: bool = True) -> Prediction:
        """The :class:`Prediction` of an answered estimate: rotation, up vector and (optionally) the upright image."""
        pitch, roll = float(estimate.pitch), float(estimate.roll)
        rotation = rotation_matrix_double(pitch, roll)  # ``up`` (float64) is its third column to rounding
        upright = None
        if return_image:
            upright = (
                estimate.generated if self.mode == "lut" else correct_uint8(image, pitch, roll, device=self.device)
            )
        extra = {"source": estimate.source}
        if math.isfinite(estimate.sigma_deg):
            extra["sigma_deg"] = round(float(estimate.sigma_deg), 3)
        return Prediction(
            pitch=pitch,
            roll=roll,
            rotation=rotation,
            up=np.asarray(estimate.up, dtype=np.float64),
            image=upright,
            method=self.method.name,
            mode=self.mode,
            confidence=float(estimate.confidence),
            extra=extra,
        )

    def __repr__(self) -> str:
        what = f"img_height={self.img_height}" if self.img_height else "training-free"
        return f"Corrector(method={self.method.name!r}, mode={self.mode!r}, device={str(self.device)!r}, {what})"


def _hybrid(prior: Any, config: Mapping[str, Any]) -> Any:
    """A hybrid method around an already built network method, with the other fields of ``config``
    (hybrid.yaml)."""
    from upright.methods import HybridMethod

    return HybridMethod(prior, **{k: v for k, v in config.items() if k not in ("_target_", "prior")})
