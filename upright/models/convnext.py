"""The CNN branch: ConvNeXt on the ERP image with HFEConvBlk (HFM + circular padding).

Layout and names follow timm's ``convnext.py`` (``stem``, ``stages.i.downsample``, ``stages.i.blocks.j``
with ``conv_dw``/``norm``/``mlp.fc1``/``mlp.fc2``/``gamma``), so ImageNet weights map one to one
(:mod:`upright.models.pretrained`). Differences from a plain ConvNeXt, all as in the released code:

- HFM (:class:`~upright.models.blocks.HighFrequencyEnhance`) before every downsampling, including the stem
  on the raw RGB input, and on the input of every block's depthwise branch (the residual adds the
  un-enhanced input);
- the 7×7 depthwise convs of the blocks pad circularly left/right (zeros top/bottom) in stage 1 only
  (``circular_padding="stage1"``, the code), in every stage (``"all"``) or nowhere (``"none"``);
- no final norm and no classifier: the branch returns the five maps Cf1..Cf5 (stem, stages 1–4).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from upright.models.blocks import HighFrequencyEnhance, LayerNorm, LayerNorm2d, pad

__all__ = ["CIRCULAR_PADDING", "Block", "ConvNeXt", "Downsample", "Mlp", "Stage", "Stem"]

CIRCULAR_PADDING = ("stage1", "all", "none")


def _hfm(enabled: bool) -> nn.Module:
    return HighFrequencyEnhance() if enabled else nn.Identity()


class Mlp(nn.Module):
    """Pointwise MLP of a ConvNeXt block (channels-last): Linear → GELU → Linear.

    Args:
        dim: input and output width.
        hidden: hidden width (4·dim in ConvNeXt).
    """

    def __init__(self, dim: int, hidden: int) -> None:
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.act = nn.GELU()
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x: Tensor) -> Tensor:
        return self.fc2(self.act(self.fc1(x)))


class Block(nn.Module):
    """HFEConvBlk: ``x + γ·MLP(LN(dwconv7×7(HFM(x))))``.

    Args:
        dim: channels.
        circular: pad the depthwise conv circularly left/right (zeros top/bottom) instead of zeros.
        hfm: apply the high-frequency module to the depthwise branch input.
        mlp_ratio: MLP hidden width as a multiple of ``dim``.
        ls_init: initial layer-scale γ.
    """

    def __init__(
        self,
        dim: int,
        *,
        circular: bool = False,
        hfm: bool = True,
        mlp_ratio: float = 4.0,
        ls_init: float = 1e-6,
    ) -> None:
        super().__init__()
        self.hfm = _hfm(hfm)
        self.pad = pad(3, circular)
        self.conv_dw = nn.Conv2d(dim, dim, 7, padding=0, groups=dim)
        self.norm = LayerNorm(dim, eps=1e-6)
        self.mlp = Mlp(dim, int(mlp_ratio * dim))
        self.gamma = nn.Parameter(torch.full((dim,), float(ls_init)))

    def forward(self, x: Tensor) -> Tensor:
        shortcut = x
        x = self.conv_dw(self.pad(self.hfm(x)))
        x = self.mlp(self.norm(x.permute(0, 2, 3, 1)))  # B×H×W×C
        return shortcut + (x * self.gamma).permute(0, 3, 1, 2)


class Stem(nn.Module):
    """HFM on the raw image, 4×4 stride-4 conv, channels-first LayerNorm.

    Args:
        in_chs: image channels.
        out_chs: stem width (dims[0]).
        hfm: apply the high-frequency module to the image first.
    """

    def __init__(self, in_chs: int, out_chs: int, *, hfm: bool = True) -> None:
        super().__init__()
        self.hfm = _hfm(hfm)
        self.conv = nn.Conv2d(in_chs, out_chs, 4, stride=4)
        self.norm = LayerNorm2d(out_chs, eps=1e-6)

    def forward(self, x: Tensor) -> Tensor:
        return self.norm(self.conv(self.hfm(x)))


class Downsample(nn.Module):
    """HFM, channels-first LayerNorm, 2×2 stride-2 conv.

    Args:
        in_chs: input channels.
        out_chs: output channels.
        hfm: apply the high-frequency module first.
    """

    def __init__(self, in_chs: int, out_chs: int, *, hfm: bool = True) -> None:
        super().__init__()
        self.hfm = _hfm(hfm)
        self.norm = LayerNorm2d(in_chs, eps=1e-6)
        self.conv = nn.Conv2d(in_chs, out_chs, 2, stride=2)

    def forward(self, x: Tensor) -> Tensor:
        return self.conv(self.norm(self.hfm(x)))


class Stage(nn.Module):
    """Optional downsampling followed by ``depth`` blocks.

    Args:
        in_chs: input channels.
        out_chs: channels of the stage.
        depth: number of blocks.
        downsample: build a :class:`Downsample` (every stage but the first); else ``nn.Identity``.
        circular: circular padding in the blocks' depthwise convs.
        hfm: high-frequency module in the downsampling and the blocks.
        ls_init: initial layer-scale γ.
    """

    def __init__(
        self,
        in_chs: int,
        out_chs: int,
        depth: int,
        *,
        downsample: bool = True,
        circular: bool = False,
        hfm: bool = True,
        ls_init: float = 1e-6,
    ) -> None:
        super().__init__()
        self.downsample = Downsample(in_chs, out_chs, hfm=hfm) if downsample else nn.Identity()
        self.blocks = nn.Sequential(
            *(Block(out_chs, circular=circular, hfm=hfm, ls_init=ls_init) for _ in range(depth))
        )

    def forward(self, x: Tensor) -> Tensor:
        return self.blocks(self.downsample(x))


class ConvNeXt(nn.Module):
    """ConvNeXt feature extractor returning ``[Cf1, …, Cf5]``: the stem output and the four stage outputs.

    Strides 4, 4, 8, 16, 32; widths ``dims[0], dims[0], dims[1], dims[2], dims[3]``. ConvNeXt-B is
    ``depths=(3, 3, 27, 3)``, ``dims=(128, 256, 512, 1024)``.

    Args:
        depths: blocks per stage.
        dims: width per stage.
        in_chs: image channels.
        circular_padding: ``"stage1"`` (the released code), ``"all"`` or ``"none"``.
        hfm: high-frequency module before every downsampling and in every block.
        ls_init: initial layer-scale γ.
    """

    def __init__(
        self,
        depths: Sequence[int] = (3, 3, 27, 3),
        dims: Sequence[int] = (128, 256, 512, 1024),
        *,
        in_chs: int = 3,
        circular_padding: str = "stage1",
        hfm: bool = True,
        ls_init: float = 1e-6,
    ) -> None:
        super().__init__()
        if circular_padding not in CIRCULAR_PADDING:
            raise ValueError(f"circular_padding must be one of {CIRCULAR_PADDING}, got {circular_padding!r}")
        if len(depths) != 4 or len(dims) != 4:
            raise ValueError(f"ConvNeXt needs 4 depths and 4 dims, got depths={depths}, dims={dims}")
        self.dims = tuple(int(d) for d in dims)
        self.stem = Stem(in_chs, self.dims[0], hfm=hfm)
        circular = [circular_padding == "all" or (circular_padding == "stage1" and i == 0) for i in range(4)]
        self.stages = nn.ModuleList(
            Stage(
                self.dims[max(i - 1, 0)],
                self.dims[i],
                int(depths[i]),
                downsample=i > 0,
                circular=circular[i],
                hfm=hfm,
                ls_init=ls_init,
            )
            for i in range(4)
        )
        self.apply(self._init_weights)

    @property
    def out_channels(self) -> tuple[int, int, int, int, int]:
        """Channels of Cf1..Cf5."""
        d = self.dims
        return (d[0], d[0], d[1], d[2], d[3])

    @staticmethod
    def _init_weights(m: nn.Module) -> None:
        if isinstance(m, nn.Conv2d | nn.Linear):
            nn.init.trunc_normal_(m.weight, std=0.02)
            if m.bias is not None:
                nn.init.zeros_(m.bias)

    def forward(self, x: Tensor) -> list[Tensor]:
        feats = [self.stem(x)]
        for stage in self.stages:
            feats.append(stage(feats[-1]))
        return feats
