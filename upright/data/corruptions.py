"""Input corruptions of the paper's robustness study (Tables VIII and IX) and label-free augmentations.

All act on float image batches B×3×H×W in [0, 1] and draw their randomness from an explicit
``torch.Generator`` so that evaluation corruptions are reproducible.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


def gaussian_noise(images: Tensor, std: float, generator: torch.Generator | None = None) -> Tensor:
    """Add N(0, std²) noise per pixel and channel, clipped to [0, 1] (Table IX: σ 0.01–0.05)."""
    if std <= 0:
        return images
    device = generator.device if generator is not None else images.device
    noise = torch.randn(images.shape, generator=generator, device=device).to(images)
    return (images + std * noise).clamp(0.0, 1.0)


def mosaic_occlusion(images: Tensor, size: int, block: int = 10, generator: torch.Generator | None = None) -> Tensor:
    """Pixelate one random ``size``×``size`` square per image with ``block``-pixel mosaic cells (Table VIII).

    Each cell of the square is replaced by its mean colour; the square's position is uniform over the
    image. ``size`` 0 returns the input unchanged.
    """
    if size <= 0:
        return images
    b, _, h, w = images.shape
    size = min(size, h, w)
    block = max(1, min(block, size))
    top = torch.randint(0, h - size + 1, (b,), generator=generator).tolist()
    left = torch.randint(0, w - size + 1, (b,), generator=generator).tolist()
    out = images.clone()
    for k, (y, x) in enumerate(zip(top, left, strict=True)):
        square = images[k : k + 1, :, y : y + size, x : x + size]
        # Mosaic cells start at the square's corner; the last row/column of cells may be partial.
        coarse = F.avg_pool2d(square, block, stride=block, ceil_mode=True)
        out[k : k + 1, :, y : y + size, x : x + size] = F.interpolate(coarse, scale_factor=block, mode="nearest")[
            ..., :size, :size
        ]
    return out


def yaw_shift(images: Tensor, generator: torch.Generator | None = None) -> Tensor:
    """Rotate each panorama about the vertical axis by a random whole number of columns (label-free)."""
    b, _, _, w = images.shape
    shifts = torch.randint(0, w, (b,), generator=generator).to(images.device)
    cols = (torch.arange(w, device=images.device)[None] - shifts[:, None]) % w  # B×W
    return images.gather(3, cols[:, None, None, :].expand_as(images))


def horizontal_flip(images: Tensor, p: float = 0.5, generator: torch.Generator | None = None) -> Tensor:
    """Mirror each panorama left-right with probability ``p`` (an upright mirror image stays upright)."""
    flip = (torch.rand(images.shape[0], generator=generator) < p).to(images.device)
    return torch.where(flip[:, None, None, None], images.flip(-1), images)


def photometric_jitter(
    images: Tensor,
    brightness: float,
    contrast: float,
    saturation: float,
    generator: torch.Generator | None = None,
) -> Tensor:
    """Random brightness, contrast and saturation factors in [1 − a, 1 + a] per image."""
    b = images.shape[0]

    def factors(amount: float) -> Tensor:
        u = torch.rand(b, 1, 1, 1, generator=generator).to(images.device, images.dtype)
        return 1.0 + amount * (2.0 * u - 1.0)

    out = images
    if brightness > 0:
        out = out * factors(brightness)
    if contrast > 0:
        mean = out.mean(dim=(1, 2, 3), keepdim=True)
        out = (out - mean) * factors(contrast) + mean
    if saturation > 0:
        gray = (0.299 * out[:, :1] + 0.587 * out[:, 1:2] + 0.114 * out[:, 2:3]).expand_as(out)
        out = (out - gray) * factors(saturation) + gray
    return out.clamp(0.0, 1.0)
