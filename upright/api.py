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
node or a notebook. Angles are degrees in the conventions of DESIGN.md §1.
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

from upright.data.io import MIN_HEIGHT, PanoramaError, check_panorama_shape, read_rgb, resize_panorama
from upright.geometry import (
    correct_bands,
    erp_to_cube,
    lut_rotation,
    rotation_matrix,
    sample_directions,
    up_vector,
    up_vector_to_angles,
)

__all__ = ["METHODS", "MODES", "Corrector", "DeclinedError", "Prediction", "load_checkpoint", "resolve_device"]

METHODS = ("network", "vp", "hybrid")
MODES = ("angle", "lut")
# Output pixels per band of the full-resolution correction (as upright.geometry.sphere.MAX_PIXELS_PER_BAND).
BAND_PIXELS = 1 << 22
DECLINED = "declined: too little line evidence"


class DeclinedError(RuntimeError):
    """The training-free method found too little line evidence to answer (not a crash: a per-file error)."""


@dataclass
class Prediction:
    """One corrected panorama.

    Attributes:
        pitch, roll: the estimated tilt of the camera, degrees (DESIGN.md §1).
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


def resolve_device(device: str | torch.device | None) -> torch.device:
    """``auto``/``None`` → cuda when available, else cpu; anything else as given (checked for CUDA)."""
    if device is None or str(device) == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    device = torch.device(device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={device}: CUDA is not available on this machine (use --device cpu)")
    return device


# -- checkpoints ---------------------------------------------------------------------------------------------------
def _describe(network: Mapping[str, Any]) -> str:
    return f"preset={network.get('preset', 'paper')!r}, variant={network.get('variant') or 'full'!r}"


def load_checkpoint(
    path: str | Path, *, preset: str | None = None, variant: str | None = None
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """Rebuild the network of a training checkpoint and load its weights.

    Reads with ``torch.load(weights_only=True)``. ``preset`` / ``variant``, when given, are expectations: a
    checkpoint of another preset or variant raises ``ValueError`` naming both. A state dict that does not fit
    the rebuilt network raises ``ValueError`` naming the checkpoint and the mismatching keys or shapes.

    Returns:
        (network in eval mode on the CPU, the checkpoint's ``network`` hyper-parameters).
    """
    from upright.models import build_network

    path = Path(path).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such checkpoint file")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # noqa: BLE001 - any unpickling/format error becomes one clear message
        raise ValueError(f"{path}: not a loadable checkpoint (torch.load weights_only=True): {error}") from error
    if not isinstance(checkpoint, Mapping) or "state_dict" not in checkpoint:
        raise ValueError(f"{path}: not a training checkpoint (no 'state_dict'; written by train.py?)")
    hparams = checkpoint.get("hyper_parameters") or {}
    network = dict(hparams.get("network") or {})
    if not network:
        raise ValueError(f"{path}: checkpoint has no 'network' hyper-parameters (written by train.py?)")
    have_preset, have_variant = network.get("preset", "paper"), network.get("variant") or "full"
    wrong = []
    if preset is not None and preset != have_preset:
        wrong.append(f"preset={preset!r}")
    if variant is not None and variant != have_variant:
        wrong.append(f"variant={variant!r}")
    if wrong:
        raise ValueError(f"{path}: checkpoint is {_describe(network)} but {', '.join(wrong)} was expected")
    # Weights come from the checkpoint: never read the ImageNet initialisation it was trained from.
    kwargs = {k: v for k, v in network.items() if v is not None and k != "pretrained_path"}
    try:
        net = build_network(**kwargs)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{path}: cannot rebuild its network ({_describe(network)}): {error}") from error
    prefix = "net."
    state = {k[len(prefix) :]: v for k, v in checkpoint["state_dict"].items() if k.startswith(prefix)}
    expected = net.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    shapes = [
        f"{k}: checkpoint {tuple(state[k].shape)} vs network {tuple(v.shape)}"
        for k, v in expected.items()
        if k in state and tuple(state[k].shape) != tuple(v.shape)
    ]
    if missing or unexpected or shapes:
        parts = []
        for name, items in (("missing", missing), ("unexpected", unexpected), ("shape mismatch", shapes)):
            if items:
                more = f" (+{len(items) - 3} more)" if len(items) > 3 else ""
                parts.append(f"{name} {len(items)}: {', '.join(items[:3])}{more}")
        raise ValueError(
            f"{path}: its weights do not fit the network rebuilt from its hyper-parameters ({_describe(network)}): "
            + "; ".join(parts)
        )
    net.load_state_dict(state)
    return net.eval(), network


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
    image = np.asarray(image)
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
        image = np.repeat(image, 3, axis=2)
    elif image.shape[2] == 4:
        image = image[..., :3]
    return np.ascontiguousarray(image)


def correct_uint8(
    image: np.ndarray,
    pitch: float,
    roll: float,
    *,
    device: torch.device | str = "cpu",
    band_pixels: int = BAND_PIXELS,
) -> np.ndarray:
    """Angle compensation of one uint8 H×W×3 panorama at its full resolution → uint8 H×W×3.

    Same maths as :func:`upright.geometry.correct` (``upright(d) = tilted(R·d)``, bilinear, longitude wrap,
    latitude clamp), but each band of ``band_pixels`` output pixels is rounded straight into the uint8 result,
    so an 8192×4096 image needs one float32 copy of the input (plus its column-padded copy) and small bands.
    """
    device = torch.device(device)
    h, w = image.shape[:2]
    tilted = torch.empty((1, 3, h, w), dtype=torch.float32, device=device)
    tilted.copy_(torch.from_numpy(image).to(device).permute(2, 0, 1)[None])
    tilted.mul_(1.0 / 255.0)
    out = np.empty((h, w, 3), dtype=np.uint8)
    with torch.no_grad():
        for row0, row1, band in correct_bands(tilted, float(pitch), float(roll), max_pixels=band_pixels):
            band = band[0].clamp_(0, 1).mul_(255.0).round_().to(torch.uint8)  # 3×rows×w
            out[row0:row1] = band.permute(1, 2, 0).cpu().numpy()
    _release_pad_buffer(tilted)
    return out


def _release_pad_buffer(erp: Tensor) -> None:
    """Drop the geometry module's cached column-padded copy of a large image (it keeps one per shape)."""
    from upright.geometry import sphere

    buffers = getattr(sphere, "_PAD_BUFFERS", None)
    cache = getattr(buffers, "__dict__", {}).get("by_shape")
    if isinstance(cache, dict) and erp.numel() > BAND_PIXELS:
        cache.pop((*erp.shape, erp.dtype), None)


def network_input(image: np.ndarray, height: int) -> np.ndarray:
    """The network's view of a panorama: resized (area when shrinking) to height × 2·height, uint8 RGB."""
    return resize_panorama(image, height)


def angles_from_lut(lut: Tensor) -> Tensor:
    """(pitch, roll) B×2 degrees of the rotation best fitting a LUT (B×3×H×W ≈ R·d)."""
    return up_vector_to_angles(lut_rotation(lut)[..., :, 2])


# -- the corrector -------------------------------------------------------------------------------------------------
class Corrector:
    """Estimate the tilt of 360° panoramas and produce the upright image.

    Args:
        network: an :class:`upright.models.UprightNet` (or any module with ``img_height`` whose
            ``forward(erp, cube)`` returns "angles" and/or "lut"); ``None`` for ``method="vp"``.
        method: ``network``, ``vp`` (training-free lines/vanishing points) or ``hybrid`` (network prior refined
            by :func:`upright.classical.refine_with_prior`).
        mode: ``angle`` (correct the original at full resolution by the estimated angles) or ``lut`` (the
            network's generated upright panorama at its native resolution).
        device: ``auto``, ``cpu``, ``cuda``, ``cuda:1``, ...
        window_deg: hybrid search radius around the network's answer, degrees.
        vp: :class:`upright.classical.VPConfig` overrides for ``vp``/``hybrid``.
        source: where the network came from (for messages).
    """

    def __init__(
        self,
        network: torch.nn.Module | None = None,
        *,
        method: str = "network",
        mode: str = "angle",
        device: str | torch.device | None = "cpu",
        window_deg: float = 10.0,
        vp: Mapping[str, Any] | None = None,
        source: str | None = None,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"method={method!r}: choose one of {METHODS}")
        if mode not in MODES:
            raise ValueError(f"mode={mode!r}: choose one of {MODES}")
        if method != "vp" and network is None:
            raise ValueError(f"method={method} needs a trained network (Corrector.from_checkpoint(PATH))")
        if method == "vp" and mode == "lut":
            raise ValueError("mode=lut needs a network with a LUT head; the training-free method vp has none")
        self.device = resolve_device(device)
        self.method, self.mode, self.source = method, mode, source
        self.window_deg = float(window_deg)
        self.net = network.to(self.device).eval() if network is not None else None
        self.img_height = int(getattr(network, "img_height", 0)) if network is not None else None
        self._vp_overrides = dict(vp or {})
        self._vp_config = None
        self.has_angles = self.has_lut = False
        if self.net is not None:
            heads = getattr(self.net, "heads", None)
            if isinstance(heads, torch.nn.ModuleDict):
                self.has_angles, self.has_lut = "angle" in heads, "lut" in heads
            else:  # any other module: look at what it returns
                h = self.img_height
                with torch.no_grad():
                    outputs = self._outputs(torch.zeros(1, 3, h, 2 * h, device=self.device))
                self.has_angles, self.has_lut = "angles" in outputs, "lut" in outputs
            if mode == "lut" and not self.has_lut:
                raise ValueError(f"mode=lut: the network of {source or 'this model'} has no LUT head (variant)")

    @classmethod
    def from_checkpoint(
        cls,
        path: str | Path,
        device: str | torch.device | None = "cpu",
        *,
        preset: str | None = None,
        variant: str | None = None,
        **kwargs: Any,
    ) -> Corrector:
        """A corrector around the network of a training checkpoint (``torch.load(weights_only=True)``).

        ``preset`` / ``variant`` are optional expectations (a checkpoint of another one raises ``ValueError``
        naming both); ``kwargs`` go to :class:`Corrector` (``method``, ``mode``, ``window_deg``, ``vp``).
        """
        net, _ = load_checkpoint(path, preset=preset, variant=variant)
        return cls(net, device=device, source=str(path), **kwargs)

    @classmethod
    def vp(cls, device: str | torch.device | None = "cpu", **kwargs: Any) -> Corrector:
        """The training-free line / vanishing-point method (no checkpoint); declines weak evidence."""
        return cls(None, method="vp", device=device, **kwargs)

    # -- internals ---------------------------------------------------------------------------------------------
    def _outputs(self, erp: Tensor) -> dict[str, Tensor]:
        cube = erp_to_cube(erp, self.img_height // 2)
        return self.net(erp, cube)

    @property
    def vp_config(self) -> Any:
        """The :class:`upright.classical.VPConfig` of the line method."""
        if self._vp_config is None:
            from upright.classical import VPConfig

            self._vp_config = VPConfig(**self._vp_overrides)
        return self._vp_config

    def _network(self, images: Sequence[np.ndarray]) -> tuple[Tensor, Tensor | None, Tensor]:
        """(angles B×2 on CPU, generated upright B×3×h×w or None, network inputs B×3×h×w) for uint8 RGB images."""
        h = self.img_height
        batch = np.stack([network_input(image, h) for image in images])  # B×h×2h×3 uint8
        erp = torch.from_numpy(batch).to(self.device).permute(0, 3, 1, 2).float().div_(255.0).contiguous()
        with torch.no_grad():
            outputs = self._outputs(erp)
            lut = outputs.get("lut")
            angles = outputs["angles"] if "angles" in outputs else angles_from_lut(lut.float())
            generated = None
            if self.mode == "lut":
                generated = sample_directions(erp, lut.to(erp.dtype)).clamp_(0, 1)
        return angles.float().cpu(), generated, erp

    def _line_method(self, image: np.ndarray, prior: tuple[float, float] | None) -> tuple[float, float, float]:
        from upright.classical import estimate_up, refine_with_prior

        if prior is None:
            result = estimate_up(image, config=self.vp_config)
            if result is None:
                raise DeclinedError(DECLINED)
        else:
            result = refine_with_prior(image, *prior, window_deg=self.window_deg, config=self.vp_config)
        return float(result.pitch), float(result.roll), float(result.confidence)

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

        The line method may raise :class:`DeclinedError` for an image; use :meth:`estimate` per image to
        handle that per file.
        """
        estimates = self.estimate(images)
        results = []
        for image, (pitch, roll, confidence, generated) in zip(images, estimates, strict=True):
            results.append(self.finish(image, pitch, roll, confidence, generated, return_image=return_image))
        return results

    def estimate(
        self, images: Sequence[np.ndarray], *, errors: list[Exception | None] | None = None
    ) -> list[tuple[float, float, float | None, np.ndarray | None]]:
        """(pitch, roll, confidence, generated uint8 image or None) per uint8 RGB panorama.

        With ``errors`` (a list), a declined line-method answer is recorded there (``None`` elsewhere) and its
        entry is ``(nan, nan, None, None)`` instead of raising.
        """
        for k, image in enumerate(images):
            if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
                raise PanoramaError(f"image {k}: expected uint8 H×W×3 RGB, got {image.dtype} {image.shape}")
            if image.shape[0] < MIN_HEIGHT:
                raise PanoramaError(f"image {k}: {image.shape[1]}×{image.shape[0]} is too small")
        n = len(images)
        angles: list[tuple[float, float]] = [(math.nan, math.nan)] * n
        generated: list[np.ndarray | None] = [None] * n
        confidence: list[float | None] = [None] * n
        if self.net is not None and n:
            net_angles, upright, _ = self._network(images)
            angles = [tuple(row) for row in net_angles.tolist()]
            if upright is not None:
                u8 = upright.mul_(255.0).round_().to(torch.uint8).permute(0, 2, 3, 1).cpu().numpy()
                generated = list(u8)
        if self.method in ("vp", "hybrid"):
            for k, image in enumerate(images):
                prior = angles[k] if self.method == "hybrid" else None
                try:
                    pitch, roll, conf = self._line_method(image, prior)
                except DeclinedError as error:
                    if errors is None:
                        raise
                    errors.append(error)
                    continue
                angles[k], confidence[k] = (pitch, roll), conf
                if errors is not None:
                    errors.append(None)
        elif errors is not None:
            errors.extend([None] * n)
        return [(p, r, c, g) for (p, r), c, g in zip(angles, confidence, generated, strict=True)]

    def finish(
        self,
        image: np.ndarray,
        pitch: float,
        roll: float,
        confidence: float | None = None,
        generated: np.ndarray | None = None,
        *,
        return_image: bool = True,
    ) -> Prediction:
        """The :class:`Prediction` of estimated angles: rotation, up vector and (optionally) the upright image."""
        rotation = rotation_matrix(float(pitch), float(roll)).double().numpy()
        up = up_vector(float(pitch), float(roll)).double().numpy()
        upright = None
        if return_image:
            upright = generated if self.mode == "lut" else correct_uint8(image, pitch, roll, device=self.device)
        return Prediction(
            pitch=float(pitch),
            roll=float(roll),
            rotation=rotation,
            up=up,
            image=upright,
            method=self.method,
            mode=self.mode,
            confidence=confidence,
        )

    def __repr__(self) -> str:
        what = f"img_height={self.img_height}" if self.net is not None else "training-free"
        return f"Corrector(method={self.method!r}, mode={self.mode!r}, device={str(self.device)!r}, {what})"
