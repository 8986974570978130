"""thop-style complexity counting with forward hooks (thop itself is not installed).

Mirrors ``thop.profile`` (0.1.x), which produced Table X:

- only *leaf* modules whose exact type is registered are counted (a subclass such as our ConvNeXt
  ``LayerNorm``, like the released code's custom LayerNorm, is not);
- only modules that run in the forward pass count: parameters are counted once per executed module (a
  module's whole ``parameters()``), operations on every call;
- parameters outside registered modules (ConvNeXt layer-scale γ, the ViT positional embedding) are not
  counted, and neither are functional ops (attention matmuls, ``grid_sample``, ``F.interpolate``, …);
- convolutions count ``out.numel() · in_chs/groups · kh·kw`` MACs (no bias), ``nn.Linear``
  ``out.numel() · in_features``, normalisation ``2·numel`` (×2 with affine), as thop does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import torch
from torch import Tensor, nn

__all__ = ["Profile", "count_macs", "count_params_thop_style", "param_bytes", "profile"]


def _conv(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    return y.numel() * (x[0].shape[1] // m.groups) * math.prod(m.weight.shape[2:])


def _linear(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    return y.numel() * m.in_features


def _norm(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    affine = getattr(m, "affine", False) or getattr(m, "elementwise_affine", False)
    return 2 * x[0].numel() * (2 if affine else 1)


def _zero(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    return 0


def _elementwise(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    return x[0].numel()


def _avgpool(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    k = m.kernel_size
    return y.numel() * ((math.prod(k) if isinstance(k, tuple) else k ** (x[0].ndim - 2)) + 1)


def _adaptive_avgpool(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    kernel = math.prod(i // o for i, o in zip(x[0].shape[2:], y.shape[2:], strict=True))
    return y.numel() * (kernel + 1)


def _upsample(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    return y.numel() * {"nearest": 1, "linear": 5, "bilinear": 11, "bicubic": 259}.get(m.mode, 0)


def _softmax(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> int:
    n = x[0].shape[m.dim if m.dim is not None else -1]
    return (x[0].numel() // n) * (2 * n - 1)


_Counter = Callable[[nn.Module, tuple[Tensor, ...], Tensor], int]

#: Exact module types thop registers, with its operation counts.
REGISTERED: dict[type[nn.Module], _Counter] = {
    **dict.fromkeys((nn.Conv1d, nn.Conv2d, nn.Conv3d, nn.ConvTranspose1d, nn.ConvTranspose2d), _conv),
    nn.ConvTranspose3d: _conv,
    **dict.fromkeys(
        (nn.BatchNorm1d, nn.BatchNorm2d, nn.BatchNorm3d, nn.SyncBatchNorm, nn.LayerNorm, nn.InstanceNorm1d),
        _norm,
    ),
    nn.InstanceNorm2d: _norm,
    nn.InstanceNorm3d: _norm,
    nn.Linear: _linear,
    nn.PReLU: _elementwise,
    nn.LeakyReLU: _elementwise,
    nn.Softmax: _softmax,
    **dict.fromkeys((nn.AvgPool1d, nn.AvgPool2d, nn.AvgPool3d), _avgpool),
    **dict.fromkeys((nn.AdaptiveAvgPool1d, nn.AdaptiveAvgPool2d, nn.AdaptiveAvgPool3d), _adaptive_avgpool),
    **dict.fromkeys((nn.Upsample, nn.UpsamplingBilinear2d, nn.UpsamplingNearest2d), _upsample),
    **dict.fromkeys(
        (
            nn.ReLU,
            nn.ReLU6,
            nn.Dropout,
            nn.ZeroPad2d,
            nn.PixelShuffle,
            nn.MaxPool1d,
            nn.MaxPool2d,
            nn.MaxPool3d,
            nn.AdaptiveMaxPool1d,
            nn.AdaptiveMaxPool2d,
            nn.AdaptiveMaxPool3d,
        ),
        _zero,
    ),
}


class Profile(dict):
    """``{"macs": int, "params": int}`` plus per-module-type MACs under "by_type"."""


@torch.no_grad()
def profile(model: nn.Module, *inputs: Any) -> Profile:
    """Run ``model(*inputs)`` once in eval mode and count thop-style MACs and parameters."""
    ops: dict[nn.Module, int] = {}
    params: dict[nn.Module, int] = {}
    by_type: dict[str, int] = {}

    def hook(m: nn.Module, x: tuple[Tensor, ...], y: Tensor) -> None:
        n = int(REGISTERED[type(m)](m, x, y))
        ops[m] = ops.get(m, 0) + n
        by_type[type(m).__name__] = by_type.get(type(m).__name__, 0) + n
        params[m] = sum(p.numel() for p in m.parameters())

    handles = [
        m.register_forward_hook(hook)
        for m in model.modules()
        if type(m) in REGISTERED and next(m.children(), None) is None
    ]
    was_training = model.training
    model.eval()
    try:
        model(*inputs)
    finally:
        model.train(was_training)
        for h in handles:
            h.remove()
    return Profile(macs=sum(ops.values()), params=sum(params.values()), by_type=by_type)


def count_macs(model: nn.Module, *inputs: Any) -> int:
    """thop-style multiply-accumulates of one forward pass of ``model(*inputs)`` (Table X's "FLOPs")."""
    return int(profile(model, *inputs)["macs"])


def count_params_thop_style(model: nn.Module, *inputs: Any) -> int:
    """Parameters of the registered leaf modules that run in ``model(*inputs)`` (Table X's "Params")."""
    return int(profile(model, *inputs)["params"])


def param_bytes(model: nn.Module, bytes_per_param: int = 4) -> int:
    """Storage of *all* parameters at ``bytes_per_param`` (Table X's "Size" is this in MiB at fp32)."""
    return bytes_per_param * sum(p.numel() for p in model.parameters())
