"""The trained network as an upright method, with two inference switches that use the sphere's symmetry.

* **Rotation ensembling** (``ensemble=K``): the network also sees K − 1 exactly rotated copies of its input —
  rotations about the camera's vertical axis (whole-column shifts by 360°/⌈K/2⌉) and left-right mirrors, both
  pure pixel permutations — and each copy's up vector is mapped back by the inverse rotation. A copy
  T_Q(d) = T(Qᵀ·d) of a camera with up vector u shows up vector Q·u, so u = Qᵀ·u_k. The K answers are combined
  by a robust (Cauchy-weighted) mean on the sphere; their median angular deviation from it, the *spread*, is
  the raw score of the confidence.
* **Iterative refinement** (``refine_steps=n``): correct the panorama by the estimate (angle compensation at
  4× the network's input size, then area-resized), estimate the residual tilt of the nearly upright result
  and compose: u ← R(u)·u_residual. Each step asks for a smaller tilt than the last, so it shrinks the error
  where the network is precise near upright — which a network trained on tilts uniform over ±90° is not (it has
  hardly seen such panoramas), hence the refiner below.
  The unrefined answer is kept in the estimate's ``extra`` (``initial_up``, ``initial_score``,
  ``initial_confidence``, ``initial_sigma_deg``: the calibration curve ``network_initial`` read at the first
  pass's spread, or the ``network`` curve where a calibration has none; ``refine_move_deg``, the angle between the
  unrefined and the refined answer). The residual may come from a
  second network (``refiner``): the shipped model has one, itself fine-tuned on nearly upright panoramas.

* **Two-view score** (``ensemble=1``): the answer is the network's on the image alone, as before, but the
  network also sees one exact copy (mirrored and turned half way about the vertical: copy 3 of
  :func:`copy_rotations`), which it should answer up to the known transform; the angle between the two
  answers, mapped back, is the raw score (``score = −disagreement``, extra ``two_view_deg``), calibrated by its
  own curves: ``network_two_view`` (:data:`TWO_VIEW_SOURCE`; the refiner's two views, after refinement) and
  ``network_two_view_initial`` (the first pass's, also the answer's without refinement). One more forward per
  image (``two_view=False`` turns it off), so confidence means something without the ensemble.

The network sees the ORIGINAL panorama resized (area interpolation) to its input size ``h × 2h``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from upright.data.io import resize_panorama
from upright.geometry import (
    correct,
    erp_to_cube,
    lut_rotation,
    rotation_matrix,
    sample_directions,
    up_from_field,
    up_vector,
    up_vector_to_angles,
)
from upright.methods.base import Estimate, Method
from upright.methods.calibration import INITIAL_SOURCE, Calibration
from upright.methods.names import READOUTS
from upright.models.checkpoint import load_checkpoint, resolve_device
from upright.models.efficientnet import channels_last_encoders, fold_batch_norms

__all__ = [
    "INITIAL_SOURCE",
    "READOUTS",
    "TWO_VIEW_SOURCE",
    "NetworkMethod",
    "copy_rotations",
    "robust_mean",
    "angles_from_lut",
]

#: the calibration curve of an ``ensemble=1`` answer's two-view disagreement (``network`` scores are ensemble spreads)
TWO_VIEW_SOURCE = "network_two_view"
#: the copy of :func:`copy_rotations` (count 4) the second view is: mirrored and turned by half a turn
TWO_VIEW_COPY = 3


def angles_from_lut(lut: Tensor) -> Tensor:
    """(pitch, roll) B×2 degrees of the rotation best fitting a LUT (B×3×H×W ≈ R·d)."""
    return up_vector_to_angles(lut_rotation(lut)[..., :, 2])


def copy_rotations(count: int, width: int) -> list[tuple[int, bool, np.ndarray]]:
    """The K exact copies of rotation ensembling: (column shift, mirrored, Q) with T_Q(d) = T(Qᵀ·d).

    Copy k is mirrored when k is odd and shifted by ``width·(k // 2) / ⌈K/2⌉`` columns (rounded to a whole
    column, so the copy is an exact pixel permutation; Q uses the rounded shift). Q = Rz(ψ) for a shift that
    moves the content ψ = 360°·shift/width to the right, times diag(1, −1, 1) for a mirror (lon → −lon).
    """
    if count < 1:
        raise ValueError(f"ensemble must be at least 1, got {count}")
    yaws = math.ceil(count / 2) if count > 1 else 1
    copies = []
    for k in range(count):
        shift = int(round(width * (k // 2) / yaws)) % width
        psi = 2 * math.pi * shift / width
        c, s = math.cos(psi), math.sin(psi)
        q = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        mirrored = k % 2 == 1
        if mirrored:
            q = q @ np.diag([1.0, -1.0, 1.0])  # mirror first (T(M d)), then shift
        copies.append((shift, mirrored, q))
    return copies


def _apply_copy(erp: Tensor, shift: int, mirrored: bool) -> Tensor:
    """T_Q of B×3×H×W images: mirror (column j → W − 1 − j), then roll the columns right by ``shift``."""
    if mirrored:
        erp = erp.flip(-1)
    return torch.roll(erp, shift, dims=-1) if shift else erp


def robust_mean(vectors: np.ndarray, scale_deg: float = 3.0, iterations: int = 10) -> tuple[np.ndarray, float]:
    """Cauchy-weighted mean direction of ``K×3`` unit vectors and their median angular deviation from it."""
    v = vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)
    mean = v.sum(0)
    mean = mean / np.linalg.norm(mean)
    for _ in range(iterations):
        theta = np.degrees(np.arccos(np.clip(v @ mean, -1.0, 1.0)))
        weights = 1.0 / (1.0 + (theta / scale_deg) ** 2)
        new = (weights[:, None] * v).sum(0)
        new = new / np.linalg.norm(new)
        if float(new @ mean) > math.cos(math.radians(1e-4)):
            mean = new
            break
        mean = new
    theta = np.degrees(np.arccos(np.clip(v @ mean, -1.0, 1.0)))
    return mean, float(np.median(theta))


class NetworkMethod(Method):
    """A trained network as a :class:`~upright.methods.base.Method`.

    Args:
        checkpoint: a training checkpoint or shipped weights file (``torch.load(weights_only=True)``);
            ``None`` loads the shipped real-photo model (:func:`upright.weights.shipped_weights`).
        network: an already built network instead of ``checkpoint`` (any module with ``img_height`` whose
            ``forward(erp, cube)`` returns ``angles`` and/or ``lut``).
        ensemble: K copies for rotation ensembling (1 = off).
        refine_steps: iterative refinement steps (0 = off).
        early_ensemble: copies in each refinement step before the last (``None``: ``ensemble``). Those steps only
            move the panorama nearer upright for the last one, which keeps ``ensemble`` copies because the
            confidence curves were fitted on its spread; fewer copies there make a second step cheaper.
        calibration: a calibration file (JSON, :mod:`upright.methods.calibration`); by default the one beside
            the weights, ``<stem>.calibration.json`` (:func:`upright.weights.calibration_beside`; what
            ``upright benchmark real --fit-calibration`` writes for the shipped model and ``upright
            reproduce-weights`` for its own), else the uncalibrated default.
        generate: also return the network's generated upright panorama (needs a LUT head).
        device: ``cpu``, ``cuda``, ``auto``, ...
        batch_size: panoramas per network call.
        readout: where the up vector is read: ``"auto"`` (the up-field head when the network has one, else
            the angle head, else the LUT), ``"angle"``, ``"field"`` or ``"lut"``.
        refiner: the network of the refinement steps: ``"auto"`` (the shipped refinement network,
            :func:`upright.weights.shipped_refiner`, when this is the shipped model and it is installed; else
            this network), ``"self"`` (this network), a checkpoint / weights file or a network module (read at
            its own ``auto`` readout, with the same ensemble). Loaded only when ``refine_steps > 0``.
        two_view: with ``ensemble=1``, score each answer by its disagreement with one exact copy (one more
            forward; the answer itself is unchanged); ``False``: no score (every answer the same confidence).
        far_move_deg: a refined answer that the refinement steps moved further than this from the unrefined one
            gets at most ``far_confidence``: the refiner was asked for a residual beyond the tilts it was trained
            on, and its spread does not know it; ``None`` turns the cap off.
        far_confidence: that cap (0.5: not below it, so a hybrid's zenith rule, which needs an unsure prior,
            does not change the answer).
    """

    name = "network"

    def __init__(
        self,
        checkpoint: str | Path | None = None,
        *,
        network: torch.nn.Module | None = None,
        ensemble: int = 1,
        refine_steps: int = 0,
        early_ensemble: int | None = None,
        calibration: str | Path | Calibration | None = None,
        generate: bool = False,
        device: str | torch.device | None = "cpu",
        batch_size: int = 16,
        readout: str = "auto",
        refiner: str | Path | torch.nn.Module = "auto",
        two_view: bool = True,
        far_move_deg: float | None = None,
        far_confidence: float = 0.5,
    ) -> None:
        from upright.weights import calibration_beside, shipped_refiner, shipped_weights

        if ensemble < 1 or refine_steps < 0 or (early_ensemble is not None and early_ensemble < 1):
            raise ValueError(
                "ensemble and early_ensemble must be >= 1 and refine_steps >= 0, "
                f"got {ensemble}, {early_ensemble}, {refine_steps}"
            )
        self.source = "network module"
        shipped = network is None and checkpoint is None
        if network is None:
            path = Path(checkpoint) if checkpoint is not None else shipped_weights()
            network, _ = load_checkpoint(path)
            # ours to change (loaded here): the same function, fewer memory passes, faster convolutions
            fold_batch_norms(network)
            channels_last_encoders(network)
            self.source = str(path)
            if calibration is None:  # the curves fitted for these weights (shipped or not), when they lie beside them
                beside = calibration_beside(path)
                calibration = beside if beside.is_file() else None
        if isinstance(calibration, str | Path):
            calibration = Calibration.load(calibration)
        self.calibration = calibration or Calibration()
        self.device = resolve_device(device)
        self.network = network.to(self.device).eval()
        self.img_height = int(getattr(network, "img_height", 0))
        if self.img_height < 8:
            raise ValueError(f"{self.source}: the network has no usable img_height ({self.img_height})")
        self.ensemble, self.refine_steps = int(ensemble), int(refine_steps)
        self.early_ensemble = self.ensemble if early_ensemble is None else int(early_ensemble)
        self.two_view = bool(two_view) and self.ensemble == 1
        self.generate, self.batch_size = generate, int(batch_size)
        self.far_move_deg = None if far_move_deg is None else float(far_move_deg)
        self.far_confidence = float(far_confidence)
        heads = getattr(self.network, "heads", None)
        if isinstance(heads, torch.nn.ModuleDict):
            self.has_angles, self.has_lut, self.has_field = "angle" in heads, "lut" in heads, "field" in heads
        else:  # any other module: look at what it returns
            with torch.no_grad():
                outputs = self._outputs(torch.zeros(1, 3, self.img_height, 2 * self.img_height, device=self.device))
            self.has_angles, self.has_lut, self.has_field = "angles" in outputs, "lut" in outputs, "field" in outputs
        if generate and not self.has_lut:
            raise ValueError(f"{self.source}: mode=lut needs a network with a LUT head")
        has = {"field": self.has_field, "angle": self.has_angles, "lut": self.has_lut}
        if readout == "auto":
            readout = next((name for name, present in has.items() if present), "angle")
        if readout not in has or not has[readout]:
            present = [name for name, ok in has.items() if ok]
            raise ValueError(f"{self.source}: readout={readout!r} is not available; this network has {present}")
        self.readout = readout
        if refiner == "auto":
            refiner = (shipped_refiner() if shipped else None) or "self"
        self.refiner: NetworkMethod = self
        same = {"ensemble": ensemble, "device": self.device, "batch_size": batch_size, "refiner": "self"}
        same["two_view"] = two_view
        if self.refine_steps and isinstance(refiner, torch.nn.Module):
            self.refiner = NetworkMethod(network=refiner, **same)
        elif self.refine_steps and str(refiner) != "self":
            self.refiner = NetworkMethod(refiner, **same)

    def to(self, device: str | torch.device) -> NetworkMethod:
        self.device = resolve_device(device)
        self.network.to(self.device)
        if self.refiner is not self:
            self.refiner.to(self.device)
        return self

    # -- network calls -----------------------------------------------------------------------------------------
    def _outputs(self, erp: Tensor) -> dict[str, Tensor]:
        return self.network(erp, erp_to_cube(erp, self.img_height // 2))

    def _up(self, erp: Tensor) -> Tensor:
        """B×3 up vectors of B×3×h×2h float inputs (one forward)."""
        outputs = self._outputs(erp)
        if self.readout == "field":
            return up_from_field(outputs["field"].double()).cpu()
        angles = outputs["angles"] if self.readout == "angle" else angles_from_lut(outputs["lut"].float())
        return up_vector(angles[:, 0].float(), angles[:, 1].float()).double().cpu()

    def ensemble_up(self, erp: Tensor, copies: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(B×3 robust-mean up vectors, B spreads in degrees) of B×3×h×2h float inputs in [0, 1] (no refinement)
        from ``copies`` rotated copies (``None``: ``ensemble``); with one copy and ``two_view``, the image's own
        answer and its disagreement with the second view (degrees)."""
        copies = self.ensemble if copies is None else copies
        if copies == 1 and self.two_view:
            shift, mirrored, q = copy_rotations(4, erp.shape[-1])[TWO_VIEW_COPY]
            ups = self._up(torch.cat([erp, _apply_copy(erp, shift, mirrored)])).numpy().reshape(2, erp.shape[0], 3)
            own, other = ups[0], ups[1] @ q  # one forward for both views; Qᵀ·u of the copy, as row vectors
            cos = (own * other).sum(-1) / (np.linalg.norm(own, axis=-1) * np.linalg.norm(other, axis=-1))
            return own / np.linalg.norm(own, axis=-1, keepdims=True), np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        views = copy_rotations(copies, erp.shape[-1])
        stacked = torch.cat([_apply_copy(erp, shift, mirrored) for shift, mirrored, _ in views])
        ups = self._up(stacked).numpy().reshape(len(views), erp.shape[0], 3)  # K×B×3
        ups = np.einsum("kji,kbj->kbi", np.stack([q for _, _, q in views]), ups)  # Qᵀ·u_k
        means, spreads = zip(*(robust_mean(ups[:, b]) for b in range(erp.shape[0])), strict=True)
        return np.stack(means), np.asarray(spreads) if len(views) > 1 else np.zeros(erp.shape[0])

    @staticmethod
    def _as_float(images: Sequence[np.ndarray], height: int, device: torch.device) -> Tensor:
        batch = np.stack([resize_panorama(image, height) for image in images])  # B×h×2h×3 uint8
        return torch.from_numpy(batch).to(device).permute(0, 3, 1, 2).float().div_(255.0).contiguous()

    def _corrected_inputs(self, fine: Tensor, ups: np.ndarray) -> Tensor:
        """The network inputs of the panoramas corrected by their current estimates (from the 4× copies)."""
        angles = up_vector_to_angles(torch.as_tensor(ups)).float().to(fine.device)
        upright = correct(fine, angles[:, 0], angles[:, 1]).clamp_(0.0, 1.0)
        return torch.nn.functional.interpolate(upright, size=(self.img_height, 2 * self.img_height), mode="area")

    def estimate(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        out: list[Estimate] = []
        for start in range(0, len(images), self.batch_size):
            out.extend(self._estimate_batch(images[start : start + self.batch_size]))
        return out

    def _estimate_batch(self, images: Sequence[np.ndarray]) -> list[Estimate]:
        h = self.img_height
        with torch.no_grad():
            erp = self._as_float(images, h, self.device)
            ups, spreads = self.ensemble_up(erp)
            initial, initial_spreads = ups.copy(), spreads.copy()
            steps = []
            if self.refine_steps:
                fine = self._as_float(images, 4 * h, self.device)
                refiner = self.refiner
                for step in range(self.refine_steps):
                    copies = self.ensemble if step == self.refine_steps - 1 else self.early_ensemble
                    residual, spreads = refiner.ensemble_up(refiner._corrected_inputs(fine, ups), copies)
                    rotations = rotation_matrix(*up_vector_to_angles(torch.as_tensor(ups)).unbind(-1)).numpy()
                    new = np.einsum("bij,bj->bi", rotations, residual)
                    steps.append(np.degrees(np.arccos(np.clip((new * ups).sum(-1), -1.0, 1.0))))
                    ups = new
            generated: list[np.ndarray | None] = [None] * len(images)
            if self.generate:
                lut = self._outputs(erp)["lut"]
                image = sample_directions(erp, lut.to(erp.dtype)).clamp_(0, 1)
                generated = list(image.mul_(255.0).round_().to(torch.uint8).permute(0, 2, 3, 1).cpu().numpy())
        results = []
        curve = TWO_VIEW_SOURCE if self.two_view else "network"
        if self.two_view and not self.refine_steps and f"{curve}_initial" in self.calibration.curves:
            curve = f"{curve}_initial"  # the first pass's two views are the whole answer
        for b in range(len(images)):
            score = -float(spreads[b])
            confidence, sigma = self.calibration(curve, score)
            extra: dict[str, Any] = {"score": score}
            if self.ensemble > 1:
                extra["spread_deg"] = float(spreads[b])
            elif self.two_view:
                extra["two_view_deg"] = float(spreads[b])
            if steps:
                extra["refine_step_deg"] = [float(s[b]) for s in steps]
                # the unrefined ensemble answer: its σ widens a hybrid's first search (first_centre)
                initial_score = -float(initial_spreads[b])
                first = f"{TWO_VIEW_SOURCE}_initial" if self.two_view else INITIAL_SOURCE
                first = first if first in self.calibration.curves else curve
                initial_confidence, initial_sigma = self.calibration(first, initial_score)
                extra["initial_up"] = [float(v) for v in initial[b]]
                extra["initial_score"] = initial_score
                extra["initial_confidence"] = float(initial_confidence)
                extra["initial_sigma_deg"] = float(initial_sigma)
                cosine = float(np.clip(initial[b] @ ups[b], -1.0, 1.0))
                extra["refine_move_deg"] = math.degrees(math.acos(cosine))
                if self.far_move_deg is not None and extra["refine_move_deg"] > self.far_move_deg:
                    confidence = min(confidence, self.far_confidence)
            results.append(
                Estimate.from_up(
                    ups[b],
                    confidence=confidence,
                    sigma_deg=sigma,
                    source="network",
                    generated=generated[b],
                    extra=extra,
                )
            )
        return results

    def __repr__(self) -> str:
        return (
            f"NetworkMethod({self.source!r}, img_height={self.img_height}, ensemble={self.ensemble}, "
            f"refine_steps={self.refine_steps}, early_ensemble={self.early_ensemble}, readout={self.readout!r}, "
            f"refiner={'self' if self.refiner is self else self.refiner.source!r}, device={str(self.device)!r})"
        )
