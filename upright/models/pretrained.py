"""Load ImageNet ConvNeXt weights from a local file into :class:`~upright.models.convnext.ConvNeXt`.

Two key layouts are understood (the module names of ours follow timm, so timm keys map almost 1:1):

=====================================  ====================================  ==============================
facebookresearch/ConvNeXt              timm                                  ours
=====================================  ====================================  ==============================
downsample_layers.0.0 (conv)           stem.0                                stem.conv
downsample_layers.0.1 (LayerNorm)      stem.1                                stem.norm
downsample_layers.i.0 (LayerNorm)      stages.i.downsample.0                 stages.i.downsample.norm
downsample_layers.i.1 (conv)           stages.i.downsample.1                 stages.i.downsample.conv
stages.i.j.dwconv                      stages.i.blocks.j.conv_dw             stages.i.blocks.j.conv_dw
stages.i.j.norm                        stages.i.blocks.j.norm                stages.i.blocks.j.norm
stages.i.j.pwconv1 / pwconv2           stages.i.blocks.j.mlp.fc1 / fc2       stages.i.blocks.j.mlp.fc1 / fc2
stages.i.j.gamma                       stages.i.blocks.j.gamma               stages.i.blocks.j.gamma
norm.*, head.*                         norm_pre.*, head.*                    (not built: ignored)
=====================================  ====================================  ==============================

Nothing is ever downloaded. The file is read with ``torch.load(weights_only=True)``; a checkpoint that
wraps the state dict under "model", "state_dict" or "model_ema" is unwrapped.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import torch
from torch import Tensor, nn

__all__ = ["LoadResult", "convert_state_dict", "detect_layout", "load_convnext_pretrained", "state_mismatch"]

log = logging.getLogger(__name__)


def state_mismatch(expected: dict[str, Tensor], given: dict[str, Tensor]) -> tuple[list[str], list[str], list[str]]:
    """(keys missing from ``given``, keys ``expected`` lacks, "key: given shape ≠ expected shape") of two state
    dicts; all three empty when ``given`` loads strictly into a module whose state dict is ``expected``."""
    missing = sorted(set(expected) - set(given))
    unexpected = sorted(set(given) - set(expected))
    shapes = [
        f"{k}: {tuple(given[k].shape)} ≠ {tuple(v.shape)}"
        for k, v in expected.items()
        if k in given and tuple(given[k].shape) != tuple(v.shape)
    ]
    return missing, unexpected, shapes


_FB_RULES = [
    (r"^downsample_layers\.0\.0\.", "stem.conv."),
    (r"^downsample_layers\.0\.1\.", "stem.norm."),
    (r"^downsample_layers\.(\d+)\.0\.", r"stages.\1.downsample.norm."),
    (r"^downsample_layers\.(\d+)\.1\.", r"stages.\1.downsample.conv."),
    (r"^stages\.(\d+)\.(\d+)\.dwconv\.", r"stages.\1.blocks.\2.conv_dw."),
    (r"^stages\.(\d+)\.(\d+)\.norm\.", r"stages.\1.blocks.\2.norm."),
    (r"^stages\.(\d+)\.(\d+)\.pwconv1\.", r"stages.\1.blocks.\2.mlp.fc1."),
    (r"^stages\.(\d+)\.(\d+)\.pwconv2\.", r"stages.\1.blocks.\2.mlp.fc2."),
    (r"^stages\.(\d+)\.(\d+)\.gamma$", r"stages.\1.blocks.\2.gamma"),
]
_TIMM_RULES = [
    (r"^stem\.0\.", "stem.conv."),
    (r"^stem\.1\.", "stem.norm."),
    (r"^stages\.(\d+)\.downsample\.0\.", r"stages.\1.downsample.norm."),
    (r"^stages\.(\d+)\.downsample\.1\.", r"stages.\1.downsample.conv."),
    (r"^stages\.(\d+)\.blocks\.(\d+)\.", r"stages.\1.blocks.\2."),
]
_CLASSIFIER = re.compile(r"^(norm|norm_pre|head|fc)(\.|$)")  # the ImageNet head: never built here


@dataclass
class LoadResult:
    """What :func:`load_convnext_pretrained` did."""

    layout: str
    loaded: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    unexpected: list[str] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)  # classifier keys, expected to be unused


def detect_layout(state: dict[str, Tensor]) -> str:
    """``"fb"`` (facebookresearch/ConvNeXt) or ``"timm"``, from the key names."""
    if any(k.startswith("downsample_layers.") for k in state):
        return "fb"
    if any(k.startswith("stem.") for k in state) or any(".blocks." in k for k in state):
        return "timm"
    raise ValueError("state dict has neither facebookresearch (downsample_layers.*) nor timm (stem.*) keys")


def convert_state_dict(state: dict[str, Tensor], layout: str | None = None) -> tuple[dict[str, Tensor], list[str]]:
    """Rename a ConvNeXt state dict to our keys; returns (renamed, ignored classifier keys).

    Keys that match no rule are kept as they are, so they show up as unexpected when loading.
    """
    layout = layout or detect_layout(state)
    rules = _FB_RULES if layout == "fb" else _TIMM_RULES
    out: dict[str, Tensor] = {}
    ignored: list[str] = []
    for key, value in state.items():
        if _CLASSIFIER.match(key):
            ignored.append(key)
            continue
        new = key
        for pattern, repl in rules:
            new, n = re.subn(pattern, repl, key)
            if n:
                break
        out[new] = value
    return out, ignored


def _unwrap(obj: object, path: Path) -> dict[str, Tensor]:
    for key in ("model", "state_dict", "model_ema"):
        if isinstance(obj, dict) and key in obj and isinstance(obj[key], dict):
            obj = obj[key]
            break
    if not isinstance(obj, dict) or not all(isinstance(v, Tensor) for v in obj.values()):
        raise ValueError(f"{path}: expected a ConvNeXt state dict (name → tensor), got {type(obj).__name__}")
    return {k.removeprefix("module."): v for k, v in obj.items()}


def load_convnext_pretrained(model: nn.Module, path: str | Path) -> LoadResult:
    """Load a local ImageNet ConvNeXt checkpoint (fb or timm layout) into ``model`` (a ConvNeXt).

    Missing and unexpected keys are reported in one logged warning; mismatched shapes raise.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: the file is not a ConvNeXt state dict, or a tensor's shape does not fit (e.g. a
            ConvNeXt-B checkpoint for a smaller preset).
    """
    path = Path(path).expanduser()
    if not path.is_file():
        raise FileNotFoundError(f"pretrained ConvNeXt weights not found: {path}")
    state = _unwrap(torch.load(path, map_location="cpu", weights_only=True), path)
    layout = detect_layout(state)
    renamed, ignored = convert_state_dict(state, layout)
    own = model.state_dict()
    bad = [
        f"{k}: file {tuple(v.shape)} vs model {tuple(own[k].shape)}"
        for k, v in renamed.items()
        if k in own and own[k].shape != v.shape
    ]
    if bad:
        raise ValueError(f"{path}: {len(bad)} tensor(s) do not fit the ConvNeXt: " + "; ".join(bad[:5]))
    res = model.load_state_dict(renamed, strict=False)
    result = LoadResult(
        layout=layout,
        loaded=sorted(set(renamed) & set(own)),
        missing=list(res.missing_keys),
        unexpected=list(res.unexpected_keys),
        ignored=ignored,
    )
    if result.missing or result.unexpected:
        log.warning(
            "loading ConvNeXt weights from %s (%s layout): %d missing key(s) %s, %d unexpected key(s) %s",
            path,
            layout,
            len(result.missing),
            result.missing,
            len(result.unexpected),
            result.unexpected,
        )
    else:
        log.info("loaded %d ConvNeXt tensors from %s (%s layout)", len(result.loaded), path, layout)
    return result
