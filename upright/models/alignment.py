"""Geometric alignment of the ViT tokens to ERP-like maps, then Table I's resolution alignment.

Both strategies turn each of the five tapped token maps (B×384×D) into a map at the resolution and width
of the CNN feature it is fused with (Cf1..Cf5: strides 4, 4, 8, 16, 32; widths c1, c1, c2, c3, c4).

- :class:`ImplicitAlignment` (Imp-Align): a learned Linear over the token axis, 384 → (H/16)·(W/16)
  (512 at 256×512), reshaped to D×(H/16)×(W/16). The code learns one projection per tap (five); the paper
  describes a single one (``shared=True``). Then 1×1 convs with PixelShuffle up, a 1×1 conv, or a 2×2
  stride-2 conv down (Table I, implicit column).
- :class:`ExplicitAlignment` (Exp-Align): each token's D values are the p×p×3 pixels of its patch
  (D = 768 = 16·16·3 for ViT-B), so inverse patchification gives a 6×3×F×F "feature cubemap" in the very
  layout the input cube was cut from (faces F, R, B, L, U, D as ``py360convert``); ``cube_to_erp`` maps it to
  a 3×H×W ERP-like map, normalised per sample to [0, 1] (the code min-max normalises over the whole batch,
  which makes a sample's features depend on its batch mates). Then PixelUnshuffle chains around a 1×1 conv
  (Table I, explicit column, where the code unshuffles wherever the paper's text writes PixelShuffle).
  When D ≠ p·p·3 (small presets), a per-tap Linear(D → p·p·3) is inserted before inverse patchification.
"""

from __future__ import annotations

from collections.abc import Sequence

from torch import Tensor, nn

from upright.geometry import cube_to_erp
from upright.models.vit import unpatchify

__all__ = ["ALIGNMENTS", "ExplicitAlignment", "ImplicitAlignment", "explicit_stack", "implicit_stack"]

ALIGNMENTS = ("imp", "exp")
STRIDES = (4, 4, 8, 16, 32)  # of Cf1..Cf5 relative to the ERP image


def implicit_stack(dim: int, out_chs: int, stride: int) -> nn.Sequential:
    """Table I (implicit): from D×(H/16)×(W/16) to ``out_chs`` channels at ``stride`` (4, 8, 16 or 32)."""
    if stride == 4:  # Conv1×1 → PS(2) → Conv1×1 → PS(2)
        layers = [nn.Conv2d(dim, 4 * out_chs, 1), nn.PixelShuffle(2)]
        layers += [nn.Conv2d(out_chs, 4 * out_chs, 1), nn.PixelShuffle(2)]
    elif stride == 8:  # Conv1×1 → PS(2) → Conv1×1
        layers = [nn.Conv2d(dim, 4 * out_chs, 1), nn.PixelShuffle(2), nn.Conv2d(out_chs, out_chs, 1)]
    elif stride == 16:
        layers = [nn.Conv2d(dim, out_chs, 1)]
    elif stride == 32:
        layers = [nn.Conv2d(dim, out_chs, 2, stride=2)]
    else:
        raise ValueError(f"implicit alignment supports strides 4, 8, 16, 32, got {stride}")
    return nn.Sequential(*layers)


# (PixelUnshuffle(2) before the conv, PixelUnshuffle(2) after) per stride, as in the released code.
_EXPLICIT_SPLIT = {4: (1, 1), 8: (2, 1), 16: (3, 1), 32: (3, 2)}


def explicit_stack(in_chs: int, out_chs: int, stride: int) -> nn.Sequential:
    """Table I (explicit): from ``in_chs``×H×W to ``out_chs`` channels at ``stride``.

    ``n`` PixelUnshuffle(2) steps, a 1×1 conv, then ``m`` more (n + m = log2 stride): e.g. stage 5 of the
    paper is PU(2)×3 → Conv1×1 192→64 → PU(2)×2 → 1024×8×16.
    """
    if stride not in _EXPLICIT_SPLIT:
        raise ValueError(f"explicit alignment supports strides 4, 8, 16, 32, got {stride}")
    pre, post = _EXPLICIT_SPLIT[stride]
    if out_chs % 4**post:
        raise ValueError(f"explicit alignment: {out_chs} channels at stride {stride} must divide by {4**post}")
    layers: list[nn.Module] = [nn.PixelUnshuffle(2) for _ in range(pre)]
    layers.append(nn.Conv2d(in_chs * 4**pre, out_chs // 4**post, 1))
    layers += [nn.PixelUnshuffle(2) for _ in range(post)]
    return nn.Sequential(*layers)


def _check_size(img_height: int) -> tuple[int, int]:
    if img_height % 32:
        raise ValueError(f"image height must be a multiple of 32, got {img_height}")
    return img_height, 2 * img_height


class ImplicitAlignment(nn.Module):
    """Imp-Align: per-tap Linear over the token axis (384 → h·w), reshape, Table I stacks.

    Args:
        dim: token width D.
        out_channels: widths of Cf1..Cf5.
        img_height: ERP height H (the token grid becomes (H/16)×(H/8)).
        num_tokens: tokens per tap (384).
        shared: one projection for all taps (the paper's text) instead of one per tap (the code).
    """

    def __init__(
        self,
        dim: int,
        out_channels: Sequence[int],
        img_height: int = 256,
        num_tokens: int = 384,
        shared: bool = False,
    ) -> None:
        super().__init__()
        h, w = _check_size(img_height)
        self.grid = (h // 16, w // 16)
        n = len(out_channels)
        self.proj = nn.ModuleList(nn.Linear(num_tokens, self.grid[0] * self.grid[1]) for _ in range(1 if shared else n))
        self.stacks = nn.ModuleList(implicit_stack(dim, c, s) for c, s in zip(out_channels, STRIDES, strict=True))

    def forward(self, taps: Sequence[Tensor]) -> list[Tensor]:
        outs = []
        for i, (tokens, stack) in enumerate(zip(taps, self.stacks, strict=True)):
            x = self.proj[i % len(self.proj)](tokens.transpose(1, 2))  # B×D×(h·w)
            outs.append(stack(x.reshape(*x.shape[:2], *self.grid)))
        return outs


class ExplicitAlignment(nn.Module):
    """Exp-Align: inverse patchify to a feature cubemap, ``cube_to_erp``, per-sample min-max, Table I stacks.

    Args:
        dim: token width D.
        patch: ViT patch size p (face / 8).
        out_channels: widths of Cf1..Cf5.
        img_height: ERP height H of the ERP-like map.
        in_chs: image channels; each token is read as p×p×in_chs pixels.
        eps: guards the min-max normalisation of a constant map.
    """

    def __init__(
        self,
        dim: int,
        patch: int,
        out_channels: Sequence[int],
        img_height: int = 256,
        in_chs: int = 3,
        eps: float = 1e-6,
    ) -> None:
        super().__init__()
        self.size = _check_size(img_height)
        self.patch, self.eps = patch, eps
        pix = patch * patch * in_chs
        n = len(out_channels)
        self.unembed = nn.ModuleList(nn.Identity() if dim == pix else nn.Linear(dim, pix) for _ in range(n))
        self.stacks = nn.ModuleList(explicit_stack(in_chs, c, s) for c, s in zip(out_channels, STRIDES, strict=True))

    def erp_like(self, tokens: Tensor, index: int = 0) -> Tensor:
        """Tokens B×384×D of tap ``index`` → the normalised ERP-like map B×C×H×W."""
        cube = unpatchify(self.unembed[index](tokens), self.patch)  # B×6×C×F×F
        x = cube_to_erp(cube, *self.size)
        lo = x.amin(dim=(1, 2, 3), keepdim=True)
        hi = x.amax(dim=(1, 2, 3), keepdim=True)
        return (x - lo) / (hi - lo).clamp_min(self.eps)

    def forward(self, taps: Sequence[Tensor]) -> list[Tensor]:
        return [stack(self.erp_like(t, i)) for i, (t, stack) in enumerate(zip(taps, self.stacks, strict=True))]
