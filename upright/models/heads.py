"""Output heads. Each takes the encoder's :class:`Features` and returns a dict of named outputs.

- :class:`EulerAngleHead` (the paper's): pool the raw deepest map → Linear(→2) → sigmoid·180 − 90.
- :class:`UpVectorHead` (beyond the paper): Linear(→3) → normalise → the up vector u = R·ẑ =
  (sin p cos r, −sin r, cos p cos r), converted to (pitch, roll) by ``upright.geometry.up_vector_to_angles``
  (roll = −asin u_y, pitch = atan2(u_x, u_z); unique for |p|, |r| ≤ 90°). It also returns "up" (B×3) for a
  chord loss.
- :class:`LUTHead`: channel attention per scale, then the decoder of Algorithm 1.
- :class:`UpFieldHead` (beyond the paper): a light decoder to stride 4 that predicts, at every pixel, the up
  vector in that pixel's local frame (:func:`upright.geometry.up_field`): a dense, local target (where "up"
  points in the image there, and how high the pixel is), read back to one up vector by
  :func:`upright.geometry.up_from_field`.

``pool="avg"`` is the paper's global average pool; ``pool="flatten"`` keeps the spatial layout
(flatten + Linear), which helps because the tilt direction in the ERP depends on absolute longitude.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from upright.geometry import up_vector_to_angles
from upright.models.blocks import ChannelAttention, ConvELU, conv3x3
from upright.models.decoder import LUTDecoder, UpFuse

__all__ = [
    "ANGLE_HEADS",
    "ANGLE_POOLS",
    "EulerAngleHead",
    "Features",
    "LUTHead",
    "UpFieldHead",
    "UpVectorHead",
    "angle_head",
    "pooling",
]

ANGLE_HEADS = ("euler", "up")
ANGLE_POOLS = ("avg", "flatten")


class Features(NamedTuple):
    """What an encoder hands to the heads."""

    maps: list[Tensor]  # five maps at strides 4, 4, 8, 16, 32 for the LUT path
    angle: Tensor  # B×C×h×w map for the angle head (raw Cf5 of the CNN)


def pooling(pool: str, chs: int, grid: tuple[int, int], resample: bool = False) -> tuple[nn.Module, int]:
    """The pooling of an angle head and the width of its output vector.

    Args:
        pool: ``"avg"`` (global average) or ``"flatten"`` (keep the h×w layout).
        chs: channels of the pooled map.
        grid: the spatial size (h, w) that ``"flatten"`` keeps.
        resample: the map is not ``grid`` in size: area-average it to ``grid`` first (a head trained at one
            input size then reads a network run at a multiple of it).
    """
    if pool == "avg":
        return nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Flatten(1)), chs
    if pool == "flatten":
        flatten = nn.Sequential(nn.AdaptiveAvgPool2d(grid), nn.Flatten(1)) if resample else nn.Flatten(1)
        return flatten, chs * grid[0] * grid[1]
    raise ValueError(f"angle_pool must be one of {ANGLE_POOLS}, got {pool!r}")


class EulerAngleHead(nn.Module):
    """[pitch, roll] in degrees = sigmoid(Linear(pool(x)))·180 − 90 (paper Eq. 2).

    Args:
        chs: channels of the input map.
        pool: ``"avg"`` or ``"flatten"``.
        grid: spatial size that ``"flatten"`` keeps.
        resample: the input map is not ``grid`` in size (:func:`pooling`).
    """

    def __init__(self, chs: int, pool: str = "avg", grid: tuple[int, int] = (8, 16), resample: bool = False) -> None:
        super().__init__()
        self.pool, width = pooling(pool, chs, grid, resample)
        self.fc = nn.Linear(width, 2)

    def forward(self, feats: Features) -> dict[str, Tensor]:
        return {"angles": torch.sigmoid(self.fc(self.pool(feats.angle))) * 180 - 90}


class UpVectorHead(nn.Module):
    """Predict the unit up vector R·ẑ and convert it to [pitch, roll] in degrees.

    The bias starts at (0, 0, 1) so an untrained head predicts the upright pose, as the Euler head's
    sigmoid(0)·180 − 90 = 0 does.

    Args:
        chs: channels of the input map.
        pool: ``"avg"`` or ``"flatten"``.
        grid: spatial size that ``"flatten"`` keeps.
        resample: the input map is not ``grid`` in size (:func:`pooling`).
    """

    def __init__(self, chs: int, pool: str = "avg", grid: tuple[int, int] = (8, 16), resample: bool = False) -> None:
        super().__init__()
        self.pool, width = pooling(pool, chs, grid, resample)
        self.fc = nn.Linear(width, 3)
        with torch.no_grad():
            self.fc.bias.copy_(torch.tensor([0.0, 0.0, 1.0]))

    def forward(self, feats: Features) -> dict[str, Tensor]:
        up = F.normalize(self.fc(self.pool(feats.angle)), dim=-1)
        return {"angles": up_vector_to_angles(up), "up": up}


class LUTHead(nn.Module):
    """Channel attention on each of the five maps (TCf1..TCf5), then :class:`LUTDecoder` → B×3×H×W.

    Args:
        channels: widths of the five maps.
        channel_attention: build the channel attention (else ``nn.Identity``).
        ca_ratio: its bottleneck ratio (0.8).
        output: the decoder's output, ``"direct"`` (the paper) or ``"column_rotation"``
            (:class:`~upright.models.decoder.LUTDecoder`).
    """

    def __init__(
        self,
        channels: Sequence[int] = (128, 128, 256, 512, 1024),
        *,
        channel_attention: bool = True,
        ca_ratio: float = 0.8,
        output: str = "direct",
    ) -> None:
        super().__init__()
        self.ca = nn.ModuleList(ChannelAttention(c, ca_ratio) if channel_attention else nn.Identity() for c in channels)
        self.decoder = LUTDecoder(channels, output=output)

    def forward(self, feats: Features) -> dict[str, Tensor]:
        return {"lut": self.decoder([ca(x) for ca, x in zip(self.ca, feats.maps, strict=True)])}


class UpFieldHead(nn.Module):
    """TCf5 → ConvELU → three nearest-×2 + skip fusions (TCf4, TCf3, TCf2) → conv3×3 → tanh: ``"field"``
    B×3×(H/4)×(W/4), the up vector in each pixel's local frame (circular-padded convolutions, as the decoder).

    Args:
        channels: widths of the five maps (c1, c1, c2, c3, c4).
    """

    def __init__(self, channels: Sequence[int] = (128, 128, 256, 512, 1024)) -> None:
        super().__init__()
        c1, _, c2, c3, c4 = (int(c) for c in channels)
        self.head = ConvELU(c4, c3)
        self.up4 = UpFuse(c3, c3, c3, c2)
        self.up3 = UpFuse(c2, c2, c2, c1)
        self.up2 = UpFuse(c1, c1, c1, c1)
        self.out = conv3x3(c1, 3)

    def forward(self, feats: Features) -> dict[str, Tensor]:
        _, t2, t3, t4, t5 = feats.maps
        x = self.up2(self.up3(self.up4(self.head(t5), t4), t3), t2)
        return {"field": torch.tanh(self.out(x))}


def angle_head(kind: str, chs: int, pool: str, grid: tuple[int, int], resample: bool = False) -> nn.Module:
    """Build the angle head ``kind`` (``"euler"`` or ``"up"``)."""
    if kind == "euler":
        return EulerAngleHead(chs, pool, grid, resample)
    if kind == "up":
        return UpVectorHead(chs, pool, grid, resample)
    raise ValueError(f"angle_head must be one of {ANGLE_HEADS}, got {kind!r}")
