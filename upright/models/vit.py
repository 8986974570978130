"""The ViT branch on the cubemap (lucidrains ``vit.py`` style, as in the released code).

The six faces are cut into ``patch×patch`` patches (patch = face/8, 16 at 128 px), giving 6·8·8 = 384
tokens ordered face-major then row-major; a patch vector is ordered (p1, p2, c), i.e. the pixels of a patch
row by row with the three colours innermost. Linear patch embedding (no norm on patches), learned
positional embedding initialised with ``randn``, no cls token, pre-norm blocks with qkv without bias, no
final norm. The outputs after the ``taps`` blocks (1-based; the code's 4, 6, 8, 10, 12) are returned.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn

__all__ = ["Attention", "CubeViT", "FeedForward", "TransformerBlock", "default_taps", "patchify", "unpatchify"]

GRID = 8  # patches per face side: 8×8 per face, 384 tokens in all


def patchify(cube: Tensor, patch: int) -> Tensor:
    """B×6×C×F×F → B×(6·F/p·F/p)×(p·p·C): tokens face-major then row-major, patch vectors (p1, p2, c)."""
    b, n, c, f, _ = cube.shape
    g = f // patch
    x = cube.reshape(b, n, c, g, patch, g, patch)  # b n c h p1 w p2
    return x.permute(0, 1, 3, 5, 4, 6, 2).reshape(b, n * g * g, patch * patch * c)


def unpatchify(tokens: Tensor, patch: int, faces: int = 6) -> Tensor:
    """Inverse of :func:`patchify`: B×(6·g·g)×(p·p·C) → B×6×C×(g·p)×(g·p)."""
    b, t, d = tokens.shape
    g = math.isqrt(int(t) // faces)  # int(): shapes are tensors while tracing for ONNX
    c = d // (patch * patch)
    if faces * g * g != t or c * patch * patch != d:
        raise ValueError(f"unpatchify: cannot split {t} tokens of {d} values into {faces} faces of {patch}² patches")
    x = tokens.reshape(b, faces, g, g, patch, patch, c)  # b n h w p1 p2 c
    return x.permute(0, 1, 6, 2, 4, 3, 5).reshape(b, faces, c, g * patch, g * patch)


def default_taps(depth: int) -> tuple[int, ...]:
    """Five 1-based tap blocks spread like the paper's (4, 6, 8, 10, 12) of 12: round(depth·k/6), k = 2..6."""
    return tuple(max(1, round(depth * k / 6)) for k in range(2, 7))


class FeedForward(nn.Module):
    """Pre-norm MLP: LayerNorm → Linear → GELU → Linear.

    Args:
        dim: token width.
        hidden: hidden width (3072 in the code, 768 in the paper's text).
    """

    def __init__(self, dim: int, hidden: int) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(dim)
        self.fc1 = nn.Linear(dim, hidden)
        self.act = nn.GELU()
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x: Tensor) -> Tensor:
        return self.fc2(self.act(self.fc1(self.norm(x))))


class Attention(nn.Module):
    """Pre-norm multi-head self-attention, qkv without bias, output projection with bias.

    Args:
        dim: token width.
        heads: number of heads.
        dim_head: width per head.
    """

    def __init__(self, dim: int, heads: int = 16, dim_head: int = 48) -> None:
        super().__init__()
        self.heads = heads
        inner = heads * dim_head
        self.norm = nn.LayerNorm(dim)
        self.to_qkv = nn.Linear(dim, inner * 3, bias=False)
        self.to_out = nn.Linear(inner, dim)

    def forward(self, x: Tensor) -> Tensor:
        b, t, _ = x.shape
        qkv = self.to_qkv(self.norm(x)).reshape(b, t, 3, self.heads, -1).permute(2, 0, 3, 1, 4)
        out = F.scaled_dot_product_attention(qkv[0], qkv[1], qkv[2])  # B×heads×T×dim_head
        return self.to_out(out.transpose(1, 2).reshape(b, t, -1))


class TransformerBlock(nn.Module):
    """``x + Attn(x)``, then ``x + FF(x)`` (both pre-norm).

    Args:
        dim: token width.
        heads: attention heads.
        dim_head: width per head.
        mlp_dim: hidden width of the feed-forward.
    """

    def __init__(self, dim: int, heads: int, dim_head: int, mlp_dim: int) -> None:
        super().__init__()
        self.attn = Attention(dim, heads, dim_head)
        self.ff = FeedForward(dim, mlp_dim)

    def forward(self, x: Tensor) -> Tensor:
        x = x + self.attn(x)
        return x + self.ff(x)


class CubeViT(nn.Module):
    """ViT over the 384 cubemap patch tokens, returning the token maps after the tap blocks.

    Args:
        face: cube face width in pixels (F = H/2); the patch is ``face // 8``.
        dim: token width (768 for ViT-B).
        depth: number of blocks.
        heads: attention heads.
        dim_head: width per head.
        mlp_dim: feed-forward hidden width.
        taps: 1-based indices of the blocks whose outputs are returned (five, may repeat).
        in_chs: image channels.
    """

    def __init__(
        self,
        face: int = 128,
        dim: int = 768,
        depth: int = 12,
        heads: int = 16,
        dim_head: int = 48,
        mlp_dim: int = 3072,
        taps: Sequence[int] | None = None,
        in_chs: int = 3,
    ) -> None:
        super().__init__()
        if face % GRID:
            raise ValueError(f"cube face width must be a multiple of {GRID}, got {face}")
        self.taps = tuple(int(t) for t in (taps if taps is not None else default_taps(depth)))
        if len(self.taps) != 5 or not all(1 <= t <= depth for t in self.taps) or max(self.taps) != depth:
            # The last block must be tapped: blocks after it would be built but never used.
            raise ValueError(f"ViT taps must be five blocks in 1..{depth} ending at {depth}, got {self.taps}")
        self.face, self.patch, self.dim = face, face // GRID, dim
        self.num_tokens = 6 * GRID * GRID
        self.patch_dim = self.patch * self.patch * in_chs
        self.patch_embed = nn.Linear(self.patch_dim, dim)
        self.pos_embed = nn.Parameter(torch.randn(1, self.num_tokens, dim))
        self.blocks = nn.ModuleList(TransformerBlock(dim, heads, dim_head, mlp_dim) for _ in range(depth))

    def forward(self, cube: Tensor) -> list[Tensor]:
        x = self.patch_embed(patchify(cube, self.patch)) + self.pos_embed  # B×384×dim
        outs = []
        for blk in self.blocks:
            x = blk(x)
            outs.append(x)
        return [outs[t - 1] for t in self.taps]
