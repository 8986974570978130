"""Adaptive global–local fusion (paper Eqs. 3–11, the code's ``FeatureFusionBlock_ADD``).

All 3×3 convs pad circularly left/right and with zeros top/bottom.
"""

from __future__ import annotations

from torch import Tensor, nn

from upright.models.blocks import conv3x3

__all__ = ["FusionBlock", "ResBlock"]


class ResBlock(nn.Module):
    """``relu(x + BN(conv3(relu(BN(conv3(x))))))`` (Eqs. 10–11).

    Args:
        chs: channels.
    """

    def __init__(self, chs: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            conv3x3(chs, chs), nn.BatchNorm2d(chs), nn.ReLU(inplace=True), conv3x3(chs, chs), nn.BatchNorm2d(chs)
        )
        self.act = nn.ReLU(inplace=True)

    def forward(self, x: Tensor) -> Tensor:
        return self.act(x + self.body(x))


class FusionBlock(nn.Module):
    """Fuse a ViT map ``tf`` and a CNN map ``cf`` of equal shape.

    ``attn = σ(conv1(relu(conv3(tf + cf))))`` (Eqs. 3–5), ``fused = tf·attn + cf·(1 − attn)`` (Eqs. 6–8),
    ``fused = relu(conv3(fused))`` (Eq. 9), then :class:`ResBlock` (Eqs. 10–11).

    Args:
        chs: channels of both inputs and of the output.
    """

    def __init__(self, chs: int) -> None:
        super().__init__()
        self.attn = nn.Sequential(
            conv3x3(chs, chs), nn.ReLU(inplace=True), nn.Conv2d(chs, chs, 1, bias=False), nn.Sigmoid()
        )
        self.refine = nn.Sequential(conv3x3(chs, chs), nn.ReLU(inplace=True))
        self.res = ResBlock(chs)

    def forward(self, tf: Tensor, cf: Tensor) -> Tensor:
        attn = self.attn(tf + cf)
        fused = tf * attn + cf * (1 - attn)
        return self.res(self.refine(fused))
