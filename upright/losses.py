r"""Training losses of `upright`: paper Eqs. 12–16, and the variant the released code actually trains.

Notation: ``Â`` predicted [pitch, roll] (degrees), ``A`` GT; ``T`` the tilted ERP, ``U`` the GT upright
ERP; ``V̂`` the predicted LUT (B×3×H×W), ``V`` the GT LUT (:func:`upright.geometry.upright_lut`).

.. math::
    L_{ang} &= \mathrm{SmoothL1}_{\beta=1}(\hat A, A) + w_{ai}\,\lVert \mathrm{correct}(T, \hat A) - U \rVert_1
      \qquad (12)\\
    L_{lut} &= w_{l}\,D(\hat V, V) + w_{li}\,\lVert \mathrm{sample}(T, \hat V) - U \rVert_1
      + w_{u}\,\mathrm{UnitSph}(\hat V) \qquad (13)\\
    \mathrm{UnitSph} &= \mathrm{mean}\,(\lVert \hat v \rVert - 1)^2 \ (\texttt{norm\_l2}, \text{Eq. 14's } L2)
      \quad\text{or}\quad \mathrm{mean}\,\big|\lVert \hat v \rVert - 1\big| \ (\texttt{norm}) \quad\text{or}\quad
      \mathrm{mean}\,\big|\lVert \hat v \rVert^2 - 1\big| \ (\texttt{squared\_norm}) \qquad (14)\\
    L_{per} &= \lambda\,\mathrm{LPIPS}(\hat U_{lut}, U) + \tau / \mathrm{PSNR}(\hat U_{lut}, U) \qquad (15)\\
    L &= \alpha L_{ang} + \beta L_{lut} + \gamma L_{per} \qquad (16)

with ``D`` = L1 (paper) or MSE (released) and all L1/MSE terms means over their elements. With an up-vector
head (``angle_loss="chord"``) the SmoothL1 term is replaced by the chord ``mean_b ‖û_b − u_b‖`` between the
(normalised) predicted and the GT up vectors ``u = R(p, r)·ẑ``.

Presets (:data:`PRESETS`, the one source of the loss defaults: ``UprightLoss()`` is ``official``, the typed
schema ``upright.config.LossSchema`` and the Hydra group ``loss=paper|official`` are built from it):

* ``paper`` — as written: L1 LUT, ``norm_l2`` unit term (Eq. 14: an L2 between ‖v‖ and 1), α = β = 1,
  γ = 10, λ = 1, τ = 10, image L1 once, every term differentiable (PSNR too).
* ``official`` — as released (TRN ``forward_batch``): MSE LUT, ``squared_norm`` unit term, β = 10, LUT-image
  weight 2 (counted twice), γ = 10, λ = 1, τ = 10; the unit-sphere, LUT-image, LPIPS and PSNR terms are
  computed without gradient (they were computed under ``torch.no_grad()``/numpy), so only
  SmoothL1(angles), L1(angle-corrected image) and 10·MSE(LUT) train the network. Their values still enter
  the logged total.

Heads: an output dict without ``"angles"`` (and without ``"up"``) has no angle terms (lut-only variant);
one without ``"lut"`` has no LUT and perceptual terms (angle-only variant). Beyond the paper, a network with
the up-field head (``"field"``, :class:`upright.models.heads.UpFieldHead`) adds
``field_weight · L_field``, the solid-angle weighted L1 between the predicted field and
:func:`upright.geometry.up_field` of the GT up vector (absent without that head).
"""

from __future__ import annotations

import contextlib
import copy
import logging
from typing import Any, Literal

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from upright.geometry import (
    column_directions,
    correct,
    sample_directions,
    up_field,
    up_vector,
    up_vector_to_angles,
    upright_lut,
)
from upright.metrics._warnings import warn_once
from upright.metrics.functional import batch_psnr
from upright.metrics.lpips import LPIPS

log = logging.getLogger(__name__)

AngleLoss = Literal["smooth_l1", "chord"]
LutLoss = Literal["l1", "mse"]
UnitSphere = Literal["norm_l2", "norm", "squared_norm"]

#: Constructor arguments of the two presets (plain data; the Hydra yaml files mirror them).
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "alpha": 1.0,
        "beta": 1.0,
        "gamma": 10.0,
        "lpips_weight": 1.0,
        "tau": 10.0,
        "angle_loss": "smooth_l1",
        "smooth_l1_beta": 1.0,
        "angle_image_weight": 1.0,
        "lut_loss": "l1",
        "lut_weight": 1.0,
        "lut_image_weight": 1.0,
        "unit_sphere": "norm_l2",
        "unit_weight": 1.0,
        "unit_sphere_grad": True,
        "lut_image_grad": True,
        "lpips_grad": True,
        "psnr_grad": True,
        "field_weight": 1.0,
    },
    "official": {
        "alpha": 1.0,
        "beta": 10.0,
        "gamma": 10.0,
        "lpips_weight": 1.0,
        "tau": 10.0,
        "angle_loss": "smooth_l1",
        "smooth_l1_beta": 1.0,
        "angle_image_weight": 1.0,
        "lut_loss": "mse",
        "lut_weight": 1.0,
        "lut_image_weight": 2.0,
        "unit_sphere": "squared_norm",
        "unit_weight": 1.0,
        "unit_sphere_grad": False,
        "lut_image_grad": False,
        "lpips_grad": False,
        "psnr_grad": False,
        "field_weight": 1.0,
    },
}


#: The defaults of :class:`UprightLoss` (and of the typed schema): the released code's loss.
_DEFAULT = PRESETS["official"]


# ----------------------------------------------------------------------------------------------------------
# functional helpers
# ----------------------------------------------------------------------------------------------------------
def angle_regression_loss(pred: Tensor, gt: Tensor, beta: float = 1.0) -> Tensor:
    r"""SmoothL1 on the angles in degrees (mean over B×2).

    .. math:: \ell(x) = \begin{cases} 0.5 x^2/\beta & |x| < \beta \\ |x| - 0.5\beta & \text{else} \end{cases}
    """
    return F.smooth_l1_loss(pred, gt.to(pred.dtype), beta=beta)


def chord_loss(up_pred: Tensor, up_gt: Tensor, eps: float = 1e-8) -> Tensor:
    r"""Mean chord between unit up vectors, ``mean_b ‖û_b/‖û_b‖ − u_b‖`` (``B×3`` each); 2·sin(θ/2) per sample."""
    u = up_pred / up_pred.norm(dim=-1, keepdim=True).clamp_min(eps)
    return (u - up_gt.to(u.dtype)).norm(dim=-1).mean()


def field_loss(field: Tensor, batch: dict[str, Tensor]) -> Tensor:
    """Solid-angle (cos lat) weighted mean L1 between a predicted up field (B×3×h×w) and the field of the GT
    up vector (:func:`upright.geometry.up_field` of ``batch["angles"]``)."""
    if "angles" not in batch:
        raise KeyError(f"UprightLoss: the field term needs batch['angles'] (got keys {sorted(batch)})")
    gt = batch["angles"].to(device=field.device, dtype=field.dtype)
    h, w = field.shape[-2:]
    target = up_field(up_vector(gt[:, 0], gt[:, 1]).to(field.dtype), h, w)
    weight = column_directions(h, w, device=field.device, dtype=field.dtype)[0]  # cos lat, h×w
    return ((field - target).abs().sum(1) * weight).mean() / weight.mean()


def corrected_image(tilted: Tensor, angles: Tensor, size: tuple[int, int] | None = None) -> Tensor:
    """The upright image by angle compensation, ``correct(tilted, pitch, roll)``: B×C×h×w, differentiable."""
    return correct(tilted, angles[:, 0], angles[:, 1], size=size)


def lut_image(tilted: Tensor, lut: Tensor) -> Tensor:
    """The upright image resampled through a LUT, ``sample_directions(tilted, lut)``: B×C×h×w."""
    return sample_directions(tilted, lut)


def lut_distance(pred: Tensor, gt: Tensor, kind: LutLoss = "l1") -> Tensor:
    """Mean L1 (``"l1"``, paper) or MSE (``"mse"``, released) between predicted and GT LUTs."""
    if kind == "l1":
        return F.l1_loss(pred, gt.to(pred.dtype))
    if kind == "mse":
        return F.mse_loss(pred, gt.to(pred.dtype))
    raise ValueError(f"lut_distance: kind must be 'l1' or 'mse', got {kind!r}")


def unit_sphere_loss(lut: Tensor, kind: UnitSphere = "norm_l2") -> Tensor:
    r"""Unit-sphere constraint on a LUT ``B×3×H×W``: mean ``(‖v‖ − 1)²`` (``"norm_l2"``, paper Eq. 14's L2),
    mean ``|‖v‖ − 1|`` (``"norm"``) or mean ``|‖v‖² − 1|`` (``"squared_norm"``, released)."""
    sq = (lut * lut).sum(dim=1)  # B×H×W
    if kind == "norm_l2":
        return (torch.sqrt(sq + 1e-12) - 1).square().mean()
    if kind == "norm":
        return (torch.sqrt(sq + 1e-12) - 1).abs().mean()
    if kind == "squared_norm":
        return (sq - 1).abs().mean()
    raise ValueError(f"unit_sphere_loss: kind must be 'norm_l2', 'norm' or 'squared_norm', got {kind!r}")


def _grad(enabled: bool) -> contextlib.AbstractContextManager:
    return contextlib.nullcontext() if enabled else torch.no_grad()


# ----------------------------------------------------------------------------------------------------------
# module
# ----------------------------------------------------------------------------------------------------------
class UprightLoss(nn.Module):
    r"""The total loss of Eq. 16 and its named terms, configured by plain constructor arguments.

    ``forward(outputs, batch)`` with ``outputs`` = ``{"angles": B×2 degrees, "lut": B×3×H×W, "up": B×3}``
    (any subset, at least one of them) and ``batch`` = ``{"erp": tilted B×3×H×W, "upright": B×3×H×W,
    "lut": B×3×H×W GT (recomputed from the GT angles if absent), "angles": B×2 GT degrees}`` returns a dict
    of scalars:

    ============== ==================================================================================
    key            term
    ============== ==================================================================================
    angle_reg      SmoothL1(Â, A) (``angle_loss="smooth_l1"``)
    angle_chord    mean ‖û − u‖ (``angle_loss="chord"``; û from ``outputs["up"]`` or from Â)
    angle_image    L1(correct(T, Â), U)
    angle          angle_reg|angle_chord + angle_image_weight · angle_image
    lut_dist       L1 or MSE (``lut_loss``) between V̂ and V
    lut_image      L1(sample(T, V̂), U)
    lut_unit       unit-sphere term (``unit_sphere``)
    lut            lut_weight · lut_dist + lut_image_weight · lut_image + unit_weight · lut_unit
    lpips          LPIPS(sample(T, V̂), U) (only with LPIPS weights)
    psnr           PSNR of sample(T, V̂) vs U over the batch, dB (logged; enters as τ/psnr)
    perceptual     lpips_weight · lpips + τ / psnr
    field          cos-lat weighted L1(field, up_field(u)) (only with the up-field head)
    total          α · angle + β · lut + γ · perceptual + field_weight · field (what to backpropagate)
    ============== ==================================================================================

    Terms of an absent head are absent. A term whose ``*_grad`` switch is off is computed under
    ``torch.no_grad()``: its value is in the dict (and in ``total``) but it contributes no gradient.

    The defaults are the ``official`` preset (:data:`PRESETS`).

    Args:
        alpha, beta, gamma: weights of the angle, LUT and perceptual groups (Eq. 16).
        lpips_weight: λ of Eq. 15.
        tau: τ of Eq. 15.
        angle_loss: ``"smooth_l1"`` on degrees or ``"chord"`` between up vectors.
        smooth_l1_beta: β of SmoothL1 (degrees).
        angle_image_weight: weight of the angle-corrected image L1 inside the angle group.
        lut_loss: ``"l1"`` (paper) or ``"mse"`` (released).
        lut_weight, lut_image_weight, unit_weight: weights inside the LUT group (released: 1, 2, 1).
        unit_sphere: ``"norm_l2"`` (paper), ``"norm"`` (L1 on the norm) or ``"squared_norm"`` (released).
        unit_sphere_grad, lut_image_grad, lpips_grad, psnr_grad: whether these terms backpropagate.
        lpips_path, lpips_vgg_path, lpips_lin_path: local LPIPS weights (see :mod:`upright.metrics.lpips`);
            without them the LPIPS term is left out with one warning.
        psnr_floor: lower bound of the PSNR in τ/PSNR (dB), against a division blow-up.
        field_weight: weight of the up-field term (a network with the up-field head only).

    Example:
        >>> loss = UprightLoss.from_preset("official")
        >>> sorted(loss.config)[:3]
        ['alpha', 'angle_image_weight', 'angle_loss']
    """

    def __init__(
        self,
        alpha: float = _DEFAULT["alpha"],
        beta: float = _DEFAULT["beta"],
        gamma: float = _DEFAULT["gamma"],
        lpips_weight: float = _DEFAULT["lpips_weight"],
        tau: float = _DEFAULT["tau"],
        angle_loss: AngleLoss = _DEFAULT["angle_loss"],
        smooth_l1_beta: float = _DEFAULT["smooth_l1_beta"],
        angle_image_weight: float = _DEFAULT["angle_image_weight"],
        lut_loss: LutLoss = _DEFAULT["lut_loss"],
        lut_weight: float = _DEFAULT["lut_weight"],
        lut_image_weight: float = _DEFAULT["lut_image_weight"],
        unit_sphere: UnitSphere = _DEFAULT["unit_sphere"],
        unit_weight: float = _DEFAULT["unit_weight"],
        unit_sphere_grad: bool = _DEFAULT["unit_sphere_grad"],
        lut_image_grad: bool = _DEFAULT["lut_image_grad"],
        lpips_grad: bool = _DEFAULT["lpips_grad"],
        psnr_grad: bool = _DEFAULT["psnr_grad"],
        lpips_path: str | None = None,
        lpips_vgg_path: str | None = None,
        lpips_lin_path: str | None = None,
        psnr_floor: float = 1.0,
        field_weight: float = _DEFAULT["field_weight"],
    ) -> None:
        config = {k: v for k, v in locals().items() if k not in ("self", "__class__")}
        super().__init__()
        choices = {
            "angle_loss": (angle_loss, ("smooth_l1", "chord")),
            "lut_loss": (lut_loss, ("l1", "mse")),
            "unit_sphere": (unit_sphere, ("norm_l2", "norm", "squared_norm")),
        }
        for key, (value, allowed) in choices.items():
            if value not in allowed:
                raise ValueError(f"UprightLoss: {key} must be one of {allowed}, got {value!r}")
        self.config: dict[str, Any] = config  # the plain constructor arguments (for hyper-parameters)
        self.alpha, self.beta, self.gamma = float(alpha), float(beta), float(gamma)
        self.lpips_weight, self.tau = float(lpips_weight), float(tau)
        self.angle_loss, self.smooth_l1_beta = angle_loss, float(smooth_l1_beta)
        self.angle_image_weight = float(angle_image_weight)
        self.lut_loss, self.lut_weight, self.lut_image_weight = lut_loss, float(lut_weight), float(lut_image_weight)
        self.unit_sphere, self.unit_weight = unit_sphere, float(unit_weight)
        self.unit_sphere_grad, self.lut_image_grad = bool(unit_sphere_grad), bool(lut_image_grad)
        self.lpips_grad, self.psnr_grad = bool(lpips_grad), bool(psnr_grad)
        self.psnr_floor = float(psnr_floor)
        self.field_weight = float(field_weight)
        self.lpips: LPIPS | None = None
        if lpips_path is not None or lpips_vgg_path is not None or lpips_lin_path is not None:
            self.lpips = LPIPS(path=lpips_path, vgg_path=lpips_vgg_path, lin_path=lpips_lin_path)
        elif self.gamma != 0 and self.lpips_weight != 0:
            warn_once(
                "lpips-loss",
                "LPIPS term of the perceptual loss skipped: no LPIPS weights given (set loss.lpips_path, or "
                "loss.lpips_vgg_path + loss.lpips_lin_path, to local files; nothing is downloaded). "
                "The perceptual term is then tau/PSNR only.",
            )

    @classmethod
    def from_preset(cls, name: str, **overrides: Any) -> UprightLoss:
        """Build the ``paper`` or ``official`` preset (:data:`PRESETS`), with keyword overrides."""
        if name not in PRESETS:
            raise ValueError(f"UprightLoss.from_preset: unknown preset {name!r}, expected one of {sorted(PRESETS)}")
        return cls(**{**copy.deepcopy(PRESETS[name]), **overrides})

    # ------------------------------------------------------------------------------------------------------
    def forward(self, outputs: dict[str, Tensor], batch: dict[str, Tensor]) -> dict[str, Tensor]:
        """Named loss terms and ``total`` (see the class docstring)."""
        has_angles = "angles" in outputs or "up" in outputs
        has_lut = "lut" in outputs
        if not (has_angles or has_lut or "field" in outputs):
            raise KeyError(f"UprightLoss: outputs need 'angles', 'up' or 'lut'; got keys {sorted(outputs)}")
        for key in ("erp", "upright"):
            if key not in batch:
                raise KeyError(f"UprightLoss: batch is missing {key!r} (got keys {sorted(batch)})")
        terms: dict[str, Tensor] = {}
        total = None
        if has_angles:
            terms.update(self._angle_terms(outputs, batch))
            total = self.alpha * terms["angle"]
        if has_lut:
            lut_terms = self._lut_terms(outputs, batch)
            terms.update(lut_terms)
            part = self.beta * terms["lut"]
            if "perceptual" in terms:
                part = part + self.gamma * terms["perceptual"]
            total = part if total is None else total + part
        if "field" in outputs:
            terms["field"] = field_loss(outputs["field"], batch)
            part = self.field_weight * terms["field"]
            total = part if total is None else total + part
        terms["total"] = total
        return terms

    def _angle_terms(self, outputs: dict[str, Tensor], batch: dict[str, Tensor]) -> dict[str, Tensor]:
        if "angles" not in batch:
            raise KeyError(f"UprightLoss: the angle terms need batch['angles'] (got keys {sorted(batch)})")
        gt = batch["angles"]
        angles = outputs["angles"] if "angles" in outputs else up_vector_to_angles(outputs["up"])
        gt = gt.to(device=angles.device, dtype=angles.dtype)
        if angles.shape != gt.shape or angles.ndim != 2 or angles.shape[1] != 2:
            raise ValueError(
                f"UprightLoss: outputs angles and batch['angles'] must both be B×2 [pitch, roll] degrees, "
                f"got {tuple(angles.shape)} and {tuple(gt.shape)}"
            )
        out: dict[str, Tensor] = {}
        if self.angle_loss == "chord":
            up_pred = outputs["up"] if "up" in outputs else up_vector(angles[:, 0], angles[:, 1])
            out["angle_chord"] = chord_loss(up_pred, up_vector(gt[:, 0], gt[:, 1]))
            group = out["angle_chord"]
        else:
            out["angle_reg"] = angle_regression_loss(angles, gt, self.smooth_l1_beta)
            group = out["angle_reg"]
        if self.angle_image_weight != 0:
            upright = batch["upright"]
            image = corrected_image(batch["erp"], angles, size=tuple(upright.shape[-2:]))
            out["angle_image"] = F.l1_loss(image, upright)
            group = group + self.angle_image_weight * out["angle_image"]
        out["angle"] = group
        return out

    def _lut_terms(self, outputs: dict[str, Tensor], batch: dict[str, Tensor]) -> dict[str, Tensor]:
        lut = outputs["lut"]
        if lut.ndim != 4 or lut.shape[1] != 3:
            raise ValueError(f"UprightLoss: outputs['lut'] must be B×3×H×W, got {tuple(lut.shape)}")
        gt_lut = batch.get("lut")
        if gt_lut is None:
            if "angles" not in batch:
                raise KeyError("UprightLoss: the LUT terms need batch['lut'] or batch['angles'] to build it")
            a = batch["angles"].to(device=lut.device, dtype=lut.dtype)
            gt_lut = upright_lut(a[:, 0], a[:, 1], lut.shape[-2], lut.shape[-1])
        if gt_lut.shape != lut.shape:
            raise ValueError(
                f"UprightLoss: predicted LUT {tuple(lut.shape)} and batch['lut'] {tuple(gt_lut.shape)} differ"
            )
        tilted, upright = batch["erp"], batch["upright"]
        out: dict[str, Tensor] = {"lut_dist": lut_distance(lut, gt_lut, self.lut_loss)}
        group = self.lut_weight * out["lut_dist"]
        with _grad(self.unit_sphere_grad):
            out["lut_unit"] = unit_sphere_loss(lut, self.unit_sphere)
        group = group + self.unit_weight * out["lut_unit"]

        want_perceptual = self.gamma != 0
        if self.lut_image_weight != 0 or want_perceptual:
            need_grad = self.lut_image_grad or (want_perceptual and (self.lpips_grad or self.psnr_grad))
            with _grad(need_grad):
                image = lut_image(tilted, lut)
            if image.shape != upright.shape:
                raise ValueError(
                    f"UprightLoss: the LUT-resampled image {tuple(image.shape)} and batch['upright'] "
                    f"{tuple(upright.shape)} differ in shape"
                )
            if self.lut_image_weight != 0:
                with _grad(self.lut_image_grad):
                    out["lut_image"] = F.l1_loss(image if self.lut_image_grad else image.detach(), upright)
                group = group + self.lut_image_weight * out["lut_image"]
            if want_perceptual:
                perceptual = None
                if self.lpips is not None and self.lpips_weight != 0:
                    with _grad(self.lpips_grad):
                        src = image if self.lpips_grad else image.detach()
                        out["lpips"] = self.lpips(src, upright).mean()
                    perceptual = self.lpips_weight * out["lpips"]
                if self.tau != 0:
                    with _grad(self.psnr_grad):
                        src = image if self.psnr_grad else image.detach()
                        out["psnr"] = batch_psnr(src, upright)
                    inv = self.tau / out["psnr"].clamp_min(self.psnr_floor)
                    perceptual = inv if perceptual is None else perceptual + inv
                if perceptual is not None:
                    out["perceptual"] = perceptual
        out["lut"] = group
        return out


def preset_kwargs(name: str) -> dict[str, Any]:
    """A copy of the constructor arguments of preset ``name`` (``paper`` or ``official``)."""
    if name not in PRESETS:
        raise ValueError(f"unknown loss preset {name!r}, expected one of {sorted(PRESETS)}")
    return copy.deepcopy(PRESETS[name])


__all__ = [
    "PRESETS",
    "UprightLoss",
    "angle_regression_loss",
    "chord_loss",
    "corrected_image",
    "lut_distance",
    "lut_image",
    "preset_kwargs",
    "unit_sphere_loss",
]
