"""Small building blocks shared by the branches, the fusion and the decoder.

Panorama padding: an ERP feature map wraps around horizontally (longitude) but not vertically (latitude),
so "circular" padding here means wrap left/right and zeros top/bottom (:class:`LonPad`), as in the released
code's ``layersSelfPadding`` and ConvNeXt stage 1.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = [
    "ChannelAttention",
    "ConvELU",
    "HighFrequencyEnhance",
    "ImageNorm",
    "LayerNorm",
    "LayerNorm2d",
    "LonPad",
    "conv3x3",
    "lon_pad",
    "pad",
]

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


class LayerNorm(nn.LayerNorm):
    """LayerNorm over the last (channel) dimension of a channels-last tensor (ConvNeXt block norm).

    A subclass rather than ``nn.LayerNorm`` itself, like the released code's custom LayerNorm, so that a
    thop-style counter (exact-type lookup) skips it as thop skipped theirs.
    """


class LayerNorm2d(nn.LayerNorm):
    """LayerNorm over the channels of a B×C×H×W tensor (ConvNeXt stem and downsampling norm)."""

    def forward(self, x: Tensor) -> Tensor:
        x = x.permute(0, 2, 3, 1)
        x = F.layer_norm(x, self.normalized_shape, self.weight, self.bias, self.eps)
        return x.permute(0, 3, 1, 2)


def lon_pad(x: Tensor, top: int, bottom: int, left: int, right: int) -> Tensor:
    """A B×C×H×W map padded for a convolution on an ERP: wrapped around in longitude (``left`` columns from the
    right edge, ``right`` from the left), zeros in latitude (``top`` and ``bottom`` rows) → B×C×(H+t+b)×(W+l+r).

    One allocation and one pass over ``x``, in ``x``'s memory format (a cat then a pad writes the map twice and
    fills it once, and a channels-last network would leave its layout at every padding).
    """
    h, w = x.shape[-2:]
    if max(left, right) > w:
        raise ValueError(f"lon_pad: cannot wrap {max(left, right)} columns of a map {w} wide")
    if torch.jit.is_tracing():  # (the ONNX exporter traces)
        # a traced graph does not follow writes into views of a fresh tensor: the two-step form, the same values
        return F.pad(torch.cat([x[..., w - left :], x, x[..., :right]], dim=-1), (0, 0, top, bottom))
    channels_last = x.dim() == 4 and not x.is_contiguous() and x.is_contiguous(memory_format=torch.channels_last)
    out = torch.empty(
        (*x.shape[:-2], h + top + bottom, w + left + right),
        dtype=x.dtype,
        device=x.device,
        memory_format=torch.channels_last if channels_last else torch.contiguous_format,
    )
    out[..., :top, :].zero_()
    out[..., top + h :, :].zero_()
    rows = out[..., top : top + h, :]
    rows[..., left : left + w].copy_(x)
    rows[..., :left].copy_(x[..., w - left :])
    rows[..., left + w :].copy_(x[..., :right])
    return out


class LonPad(nn.Module):
    """Pad a B×C×H×W map by ``p`` pixels: wrap left/right (longitude), zeros top/bottom (latitude).

    Args:
        p: padding on every side, in pixels.
    """

    def __init__(self, p: int) -> None:
        super().__init__()
        self.p = int(p)

    def forward(self, x: Tensor) -> Tensor:
        return lon_pad(x, self.p, self.p, self.p, self.p)

    def extra_repr(self) -> str:
        return f"p={self.p}"


def pad(p: int, circular: bool) -> nn.Module:
    """Padding module for a k×k conv with ``padding=0``: :class:`LonPad` or zero padding on all sides."""
    return LonPad(p) if circular else nn.ZeroPad2d(p)


def conv3x3(in_chs: int, out_chs: int, *, bias: bool = True, circular: bool = True) -> nn.Sequential:
    """3×3 conv, stride 1, size-preserving; pads circularly left/right and with zeros top/bottom."""
    return nn.Sequential(pad(1, circular), nn.Conv2d(in_chs, out_chs, 3, padding=0, bias=bias))


class ConvELU(nn.Sequential):
    """The decoder's ConvBlock: circular-padded 3×3 conv with bias, then ELU.

    Args:
        in_chs: input channels.
        out_chs: output channels.
    """

    def __init__(self, in_chs: int, out_chs: int) -> None:
        super().__init__(LonPad(1), nn.Conv2d(in_chs, out_chs, 3, padding=0), nn.ELU(inplace=True))


class HighFrequencyEnhance(nn.Module):
    """Parameter-free high-frequency enhancement (HFM): ``x + (x − up(avgpool2×2(x)))``.

    ``up`` is bilinear with ``align_corners=True`` back to the input size, as in the released code. The
    filter is a high-boost: it doubles the detail that a 2×2 average removes.
    """

    def forward(self, x: Tensor) -> Tensor:
        low = F.interpolate(F.avg_pool2d(x, 2), size=x.shape[-2:], mode="bilinear", align_corners=True)
        return 2 * x - low


class ChannelAttention(nn.Module):
    """Squeeze-excitation channel attention (the code's ``CALayer``), reduction ratio 0.8.

    Global average pool → 1×1 conv C→round(r·C) → ReLU → 1×1 conv back to C → sigmoid → rescale x.

    Args:
        chs: channels.
        ratio: bottleneck width as a fraction of ``chs`` (0.8 in the paper: 128 → 102).
    """

    def __init__(self, chs: int, ratio: float = 0.8) -> None:
        super().__init__()
        hidden = max(1, round(ratio * chs))
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.fc = nn.Sequential(
            nn.Conv2d(chs, hidden, 1), nn.ReLU(inplace=True), nn.Conv2d(hidden, chs, 1), nn.Sigmoid()
        )

    def forward(self, x: Tensor) -> Tensor:
        return x * self.fc(self.pool(x))


class ImageNorm(nn.Module):
    """Fixed per-channel ``(x − mean) / std`` on a ``…×3×H×W`` image in [0, 1] (ImageNet statistics).

    Args:
        mean: per-channel mean.
        std: per-channel standard deviation.
    """

    def __init__(self, mean: tuple[float, ...] = IMAGENET_MEAN, std: tuple[float, ...] = IMAGENET_STD) -> None:
        super().__init__()
        self.register_buffer("mean", torch.tensor(mean).view(-1, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(std).view(-1, 1, 1), persistent=False)

    def forward(self, x: Tensor) -> Tensor:
        return (x - self.mean) / self.std
