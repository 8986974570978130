"""The LUT decoder of Algorithm 1 (ELU convs, nearest upsampling, skips, PixelShuffle(4), 2σ − 1).

With widths c1..c4 of Cf1..Cf5 = (c1, c1, c2, c3, c4) (paper: 128, 128, 256, 512, 1024)::

    TCf5 → CB c4→c3 → ×2 → ⧺TCf4 → CB 2c3→c3 → CB c3→c2 → ×2 → ⧺TCf3 → CB 2c2→c2 → CB c2→c1 → ×2
         → ⧺TCf2 → CB 2c1→c1 → CB c1→c1/2 → ⧺TCf1 → CB (c1/2 + c1)→c1/2 → CB c1/2→16·c1/4
         → PixelShuffle(4) → CB c1/4→c1/4 → conv3×3 c1/4→3 → 2σ − 1

CB = circular-padded 3×3 conv + ELU. TCf1 is c1 = 128 wide as in the code (Algorithm 1 says 64).

Output (``output``):

- ``"direct"`` (the paper): 3 channels, ``2σ − 1``, read as the LUT itself.
- ``"column_rotation"`` (beyond the paper): 6 channels ``a, b`` (3 each), read as the rows of a rotation in
  each column's own frame (:func:`upright.geometry.from_column_frames`):
  ``lut = from_column_frames(a · cos lat + b · sin lat)``, started at ``a = x̂, b = ẑ`` (the identity LUT).
  A rigid tilt is then a map that is constant down each column and moves with a yaw of the image, which
  circular-padded convolutions can produce; the direct output must instead encode the absolute longitude
  of every pixel, which they cannot see (only the ViT branch's learned token positions carry it), so it
  learns slowly with the ViT and not at all without it (docs/ablations.md).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from upright.geometry import column_directions, from_column_frames
from upright.models.blocks import ConvELU, conv3x3

__all__ = ["LUT_OUTPUTS", "LUTDecoder"]

LUT_OUTPUTS = ("direct", "column_rotation")


class UpFuse(nn.Module):
    """Nearest ×2 upsampling (or none), concat the skip, then two ConvELU blocks.

    Args:
        in_chs: channels of the incoming map.
        skip_chs: channels of the skip map.
        mid_chs: output of the first ConvELU.
        out_chs: output of the second ConvELU.
        upsample: upsample ×2 (nearest) before the concat.
    """

    def __init__(self, in_chs: int, skip_chs: int, mid_chs: int, out_chs: int, *, upsample: bool = True) -> None:
        super().__init__()
        self.up = nn.Upsample(scale_factor=2, mode="nearest") if upsample else nn.Identity()
        self.convs = nn.Sequential(ConvELU(in_chs + skip_chs, mid_chs), ConvELU(mid_chs, out_chs))

    def forward(self, x: Tensor, skip: Tensor) -> Tensor:
        return self.convs(torch.cat([self.up(x), skip], dim=1))


class LUTDecoder(nn.Module):
    """Decode five fused maps (TCf1..TCf5, strides 4, 4, 8, 16, 32) into the B×3×H×W LUT in [−1, 1].

    Args:
        channels: widths of TCf1..TCf5, ``(c1, c1, c2, c3, c4)``.
        output: ``"direct"`` (the paper) or ``"column_rotation"`` (see the module docstring).
    """

    def __init__(self, channels: Sequence[int] = (128, 128, 256, 512, 1024), output: str = "direct") -> None:
        super().__init__()
        if output not in LUT_OUTPUTS:
            raise ValueError(f"decoder: output must be one of {LUT_OUTPUTS}, got {output!r}")
        c1, c1b, c2, c3, c4 = (int(c) for c in channels)
        if c1 != c1b or c1 % 4:
            raise ValueError(f"decoder: TCf1 and TCf2 must have equal widths divisible by 4, got {channels}")
        half, quarter = c1 // 2, c1 // 4
        self.head = ConvELU(c4, c3)
        self.up4 = UpFuse(c3, c3, c3, c2)
        self.up3 = UpFuse(c2, c2, c2, c1)
        self.up2 = UpFuse(c1, c1, c1, half)
        self.up1 = UpFuse(half, c1, half, 16 * quarter, upsample=False)
        self.shuffle = nn.PixelShuffle(4)
        last = conv3x3(quarter, 3 if output == "direct" else 6)
        self.out = nn.Sequential(ConvELU(quarter, quarter), last)
        self.finish = _direct if output == "direct" else _column_rotation
        if output == "column_rotation":  # start at the identity LUT
            conv = last[1]
            nn.init.zeros_(conv.weight)
            with torch.no_grad():
                conv.bias.copy_(torch.tensor([1.0, 0, 0, 0, 0, 1.0]))

    def forward(self, feats: Sequence[Tensor]) -> Tensor:
        t1, t2, t3, t4, t5 = feats
        x = self.up4(self.head(t5), t4)
        x = self.up3(x, t3)
        x = self.up2(x, t2)
        x = self.up1(x, t1)
        return self.finish(self.out(self.shuffle(x)))


def _direct(raw: Tensor) -> Tensor:
    return 2 * torch.sigmoid(raw) - 1


def _column_rotation(raw: Tensor) -> Tensor:
    """B×6×H×W rows (a, b) → LUT ``from_column_frames(a · cos lat + b · sin lat)``, B×3×H×W."""
    h, w = raw.shape[-2:]
    d = column_directions(h, w, device=raw.device, dtype=raw.dtype)  # 3×H×W: (cos lat, 0, sin lat)
    local = raw[:, :3] * d[0] + raw[:, 3:] * d[2]
    return from_column_frames(local)
