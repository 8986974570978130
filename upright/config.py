"""Typed schemas of the Hydra configuration, so that a wrong key or switch fails at compose time by name.

``register_configs()`` stores them in Hydra's ConfigStore as the primary config ``schema`` (first in the
defaults lists of conf/train.yaml and conf/eval.yaml): the network switches under ``model.network`` and
the loss terms under ``model.loss`` are typed (an unknown key or a value outside an enum is an error);
``None`` leaves a switch to the preset's default in :mod:`upright.models`. Keys added with ``+`` bypass the
schemas, so :func:`check_config` (first thing in train.py and eval.py) checks every known node's keys.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf

from upright.losses import PRESETS as LOSS_PRESETS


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
    angle_grid: list[int] | None = None
    up_field: bool | None = None
    vit_mlp_dim: int | None = None
    erp_imagenet_norm: bool | None = None
    cube_imagenet_norm: bool | None = None
    ls_init: float | None = None
    pretrained_path: str | None = None
    backbone: str | None = None
    convnext_depths: list[int] | None = None
    convnext_dims: list[int] | None = None
    vit_dim: int | None = None
    vit_depth: int | None = None
    vit_heads: int | None = None
    vit_dim_head: int | None = None
    vit_taps: list[int] | None = None


_LOSS = LOSS_PRESETS["official"]


@dataclass
class LossSchema:
    """Arguments of :class:`upright.losses.UprightLoss` (see its docstring); defaults: its ``official`` preset
    (``upright.losses.PRESETS``, the one source; ``loss=paper`` switches to Eqs. 12–16 as written)."""

    alpha: float = _LOSS["alpha"]
    beta: float = _LOSS["beta"]
    gamma: float = _LOSS["gamma"]
    lpips_weight: float = _LOSS["lpips_weight"]
    tau: float = _LOSS["tau"]
    angle_loss: AngleLoss = AngleLoss(_LOSS["angle_loss"])
    smooth_l1_beta: float = _LOSS["smooth_l1_beta"]
    angle_image_weight: float = _LOSS["angle_image_weight"]
    lut_loss: LutLoss = LutLoss(_LOSS["lut_loss"])
    lut_weight: float = _LOSS["lut_weight"]
    lut_image_weight: float = _LOSS["lut_image_weight"]
    unit_sphere: UnitSphere = UnitSphere(_LOSS["unit_sphere"])
    unit_weight: float = _LOSS["unit_weight"]
    unit_sphere_grad: bool = _LOSS["unit_sphere_grad"]
    lut_image_grad: bool = _LOSS["lut_image_grad"]
    lpips_grad: bool = _LOSS["lpips_grad"]
    psnr_grad: bool = _LOSS["psnr_grad"]
    lpips_path: str | None = None  # one file: torchvision vgg16 features.N.* + lpips lin{k}.model.1.weight
    lpips_vgg_path: str | None = None  # or two files: torchvision vgg16 state dict ...
    lpips_lin_path: str | None = None  # ... + lpips weights/v0.1/vgg.pth
    psnr_floor: float = 1.0
    field_weight: float = _LOSS["field_weight"]


def loss_preset_node(name: str) -> LossSchema:
    """The ``loss=<name>`` config node: the preset of ``upright.losses.PRESETS`` as a typed schema."""
    enums = {"angle_loss": AngleLoss, "lut_loss": LutLoss, "unit_sphere": UnitSphere}
    return LossSchema(**{k: enums[k](v) if k in enums else v for k, v in LOSS_PRESETS[name].items()})


@dataclass
class MetricsSchema:
    """Options of the metric objects of :class:`upright.systems.NetworkSystem`."""

    fid_weights: str | None = None
    lpips_path: str | None = None
    nrmse_normalise: str = "gt"
    decimals: int | None = None


@dataclass
class ModelSchema:
    """The ``model`` node: :class:`upright.systems.NetworkSystem` and its plain-data arguments."""

    _target_: str = "upright.systems.NetworkSystem"
    _recursive_: bool = False
    network: NetworkSchema = field(default_factory=NetworkSchema)
    loss: LossSchema = field(default_factory=LossSchema)
    optimizer: Any = field(default_factory=lambda: {"_target_": "torch.optim.Adam", "lr": 1e-4})
    scheduler: Any = None
    scheduler_interval: str = "epoch"
    metrics: MetricsSchema = field(default_factory=MetricsSchema)
    sample_every_n_val_steps: int = 50
    num_samples: int = 4
    test_ensemble: int = 1


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore (idempotent)."""
    store = ConfigStore.instance()
    store.store(name="schema", node={"model": ModelSchema})
    # data.augmentation of every DataModule config (conf/data/datamodule.yaml): the Augmentation defaults, one
    # place; a plain node (not typed), so that check_config names an unknown key and its closest valid one.
    from upright.data.transforms import Augmentation

    store.store(
        group="data/augmentation", name="default", node=dataclasses.asdict(Augmentation()), package="data.augmentation"
    )
    for name in LOSS_PRESETS:  # the loss group (loss=paper|official), straight from upright.losses.PRESETS
        store.store(group="loss", name=name, node=loss_preset_node(name), package="model.loss")


_HYDRA_KEYS = {"_target_", "_partial_", "_recursive_", "_convert_", "_args_"}


def _valid_keys(target: Any) -> set[str] | None:
    """The keyword arguments of a class (dataclass fields or ``__init__`` parameters); None if it takes **kwargs."""
    if dataclasses.is_dataclass(target):
        return {f.name for f in dataclasses.fields(target)}
    parameters = inspect.signature(target).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
        return None
    return {p.name for p in parameters if p.name != "self"}


def _target_keys(node: Any) -> set[str] | None:
    from hydra.utils import get_class

    target = node.get("_target_") if hasattr(node, "get") else None
    if not target:
        return None
    try:
        return _valid_keys(get_class(str(target)))
    except Exception:  # an unimportable target fails later, at instantiation, with Hydra's own message
        return None


def check_config(cfg: Any) -> None:
    """Refuse unknown keys before any work, naming the closest valid ones.

    Checked: ``model``, ``model.network``, ``model.loss``, ``model.metrics`` (their schemas), ``data`` (the
    arguments of its ``_target_``), ``data.augmentation`` and ``data.artefacts`` (their dataclasses) and
    ``trainer`` (the arguments of ``lightning.Trainer``), so that ``+model.network.nonexistent=1`` or
    ``+trainer.max_step=5`` fails in a fast dev run instead of being ignored or failing hours later.
    """
    from upright.data.artefacts import CameraArtefacts
    from upright.data.transforms import Augmentation

    checks: list[tuple[str, set[str] | None]] = [
        ("model", _valid_keys(ModelSchema)),
        ("model.network", _valid_keys(NetworkSchema)),
        ("model.loss", _valid_keys(LossSchema)),
        ("model.metrics", _valid_keys(MetricsSchema)),
        ("data", _target_keys(cfg.get("data") or {})),
        ("data.augmentation", _valid_keys(Augmentation)),
        ("data.artefacts", _valid_keys(CameraArtefacts)),
        ("trainer", _target_keys(cfg.get("trainer") or {})),
    ]
    for path, valid in checks:
        node = OmegaConf.select(cfg, path) if isinstance(cfg, DictConfig) else None
        if valid is None or not isinstance(node, DictConfig):
            continue
        unknown = sorted(str(k) for k in node.keys() if str(k) not in valid | _HYDRA_KEYS)
        if unknown:
            key = unknown[0]
            close = difflib.get_close_matches(key, sorted(valid), n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise ValueError(
                f"{path}: unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}{hint}; "
                f"valid keys: {', '.join(sorted(valid))}"
            )
