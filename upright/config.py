"""Typed schemas of the Hydra configuration, so that a wrong key or switch fails at compose time by name.

``register_configs()`` stores them in Hydra's ConfigStore as the primary config ``schema`` (first in the
defaults lists of conf/train.yaml and conf/eval.yaml): the network switches under ``model.network`` and
the loss terms under ``model.loss`` are typed (an unknown key or a value outside an enum is an error);
``None`` leaves a switch to the preset's default in :mod:`upright.models`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from hydra.core.config_store import ConfigStore


class Variant(Enum):
    full = "full"
    cnn_only = "cnn_only"
    vit_only = "vit_only"
    angle_only = "angle_only"
    lut_only = "lut_only"
    cnn_lut = "cnn_lut"
    vit_angle = "vit_angle"
    vit_lut = "vit_lut"


class Encoder(Enum):
    cnn = "cnn"
    vit = "vit"
    dual = "dual"


class Heads(Enum):
    joint = "joint"
    angle = "angle"
    lut = "lut"


class Alignment(Enum):
    imp = "imp"
    exp = "exp"


class CircularPadding(Enum):
    stage1 = "stage1"
    all = "all"
    none = "none"


class AngleHead(Enum):
    euler = "euler"
    up = "up"


class AnglePool(Enum):
    avg = "avg"
    flatten = "flatten"


class LutOutput(Enum):
    direct = "direct"
    column_rotation = "column_rotation"


class AngleLoss(Enum):
    smooth_l1 = "smooth_l1"
    chord = "chord"


class LutLoss(Enum):
    l1 = "l1"
    mse = "mse"


class UnitSphere(Enum):
    norm_l2 = "norm_l2"
    norm = "norm"
    squared_norm = "squared_norm"


@dataclass
class NetworkSchema:
    """Arguments of :func:`upright.models.build_network` (see its docstring)."""

    preset: str = "small"
    variant: Variant | None = None  # None: derived from encoder (branches/) and heads (task/)
    encoder: Encoder = Encoder.dual
    heads: Heads = Heads.joint
    alignment: Alignment = Alignment.imp
    img_height: int | None = None
    circular_padding: CircularPadding | None = None
    hfm: bool | None = None
    channel_attention: bool | None = None
    ca_ratio: float | None = None
    lut_output: LutOutput | None = None
    imp_shared_projection: bool | None = None
    angle_head: AngleHead | None = None
    angle_pool: AnglePool | None = None
    vit_mlp_dim: int | None = None
    erp_imagenet_norm: bool | None = None
    cube_imagenet_norm: bool | None = None
    ls_init: float | None = None
    pretrained_path: str | None = None
    convnext_depths: list[int] | None = None
    convnext_dims: list[int] | None = None
    vit_dim: int | None = None
    vit_depth: int | None = None
    vit_heads: int | None = None
    vit_dim_head: int | None = None
    vit_taps: list[int] | None = None


@dataclass
class LossSchema:
    """Arguments of :class:`upright.losses.UprightLoss` (see its docstring); defaults: the ``official`` preset
    (the released code's loss; ``loss=paper`` switches to Eqs. 12–16 as written)."""

    alpha: float = 1.0
    beta: float = 10.0
    gamma: float = 10.0
    lpips_weight: float = 1.0
    tau: float = 10.0
    angle_loss: AngleLoss = AngleLoss.smooth_l1
    smooth_l1_beta: float = 1.0
    angle_image_weight: float = 1.0
    lut_loss: LutLoss = LutLoss.mse
    lut_weight: float = 1.0
    lut_image_weight: float = 2.0
    unit_sphere: UnitSphere = UnitSphere.squared_norm
    unit_weight: float = 1.0
    unit_sphere_grad: bool = False
    lut_image_grad: bool = False
    lpips_grad: bool = False
    psnr_grad: bool = False
    lpips_path: str | None = None
    lpips_vgg_path: str | None = None
    lpips_lin_path: str | None = None
    psnr_floor: float = 1.0


@dataclass
class MetricsSchema:
    """Options of the metric objects of :class:`upright.lit.UprightSystem`."""

    fid_weights: str | None = None
    lpips_path: str | None = None
    nrmse_normalise: str = "gt"
    decimals: int | None = None


@dataclass
class ModelSchema:
    """The ``model`` node: :class:`upright.lit.UprightSystem` and its plain-data arguments."""

    _target_: str = "upright.lit.UprightSystem"
    _recursive_: bool = False
    network: NetworkSchema = field(default_factory=NetworkSchema)
    loss: LossSchema = field(default_factory=LossSchema)
    optimizer: Any = field(default_factory=lambda: {"_target_": "torch.optim.Adam", "lr": 1e-4})
    scheduler: Any = None
    scheduler_interval: str = "epoch"
    metrics: MetricsSchema = field(default_factory=MetricsSchema)
    sample_every_n_val_steps: int = 50
    num_samples: int = 4


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    ConfigStore.instance().store(name="schema", node={"model": ModelSchema})
