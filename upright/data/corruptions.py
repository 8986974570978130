"""Input corruptions of the paper's robustness study (Tables VIII and IX) and label-free augmentations.

All act on float image batches B×3×H×W in [0, 1] and draw their randomness from an explicit
``torch.Generator`` so that evaluation corruptions are reproducible.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor

from upright.geometry import erp_directions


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


def yaw_and_flip(
    images: Tensor, yaw: bool = True, flip: float = 0.5, generator: torch.Generator | None = None
) -> Tensor:
    """Label-free geometric augmentation: rotate each panorama about the vertical axis by a random whole
    number of columns (``yaw``) and mirror it left-right with probability ``flip``.

    Both are column permutations: output column j is input column (j − s) mod w, read right to left when
    mirrored. Applied as two slice copies per image (a mirrored image is flipped first, which turns its shift
    to −s): memory copies, an order of magnitude faster than a gather on the CPU. Any dtype: do it on uint8.
    """
    b, w = images.shape[0], images.shape[-1]
    shifts = torch.randint(0, w, (b,), generator=generator) if yaw else torch.zeros(b, dtype=torch.long)
    flips = torch.rand(b, generator=generator) < flip
    out = torch.empty_like(images)
    for k in range(b):
        shift, source = int(shifts[k]), images[k]
        if flips[k]:  # flip(roll(x, s)) = roll(flip(x), −s)
            shift, source = (w - shift) % w, source.flip(-1)
        out[k, ..., shift:] = source[..., : w - shift]
        out[k, ..., :shift] = source[..., w - shift :]
    return out


def upright_splice(
    images: Tensor,
    probability: float,
    width: tuple[float, float] = (0.15, 0.5),
    latitude_deg: tuple[float, float] = (10.0, 50.0),
    generator: torch.Generator | None = None,
) -> Tensor:
    """Label-free mixing of UPRIGHT panoramas: with ``probability`` per image, one region is replaced by the
    same pixels of another image of the batch; the region is, with equal odds, a span of longitudes (a fraction
    of the width uniform in ``width``, circular) or a polar cap (above latitude φ or below −φ, φ uniform in
    ``latitude_deg``).

    Every column of an upright ERP image is a meridian and every row a circle of constant elevation of an
    upright camera, so a panorama assembled from such regions of upright panoramas is upright too: its lines,
    horizon and seams (vertical meridians, horizontal latitude circles) all agree with the same gravity. Mixing
    real and synthetic samples this way puts real skies, ground and textures beside synthetic structure and
    makes new real scenes from the few real panoramas. Any dtype (do it on uint8).
    """
    b, h, w = images.shape[0], images.shape[-2], images.shape[-1]
    if probability <= 0 or b < 2:
        return images
    chosen = torch.rand(b, generator=generator) < probability
    partner = (torch.arange(b) + torch.randint(1, b, (b,), generator=generator)) % b  # never itself
    caps = torch.rand(b, generator=generator) < 0.5
    top = torch.rand(b, generator=generator) < 0.5
    fraction = torch.rand(b, generator=generator)
    starts = torch.randint(0, w, (b,), generator=generator)
    elevation = erp_directions(h, 1)[:, 0, 2]  # sin(latitude) of each row
    out = images.clone()
    for k in torch.nonzero(chosen).flatten().tolist():
        donor = images[int(partner[k])]
        if caps[k]:
            sin_phi = math.sin(math.radians(latitude_deg[0] + (latitude_deg[1] - latitude_deg[0]) * float(fraction[k])))
            rows = elevation > sin_phi if top[k] else elevation < -sin_phi
            rows = torch.nonzero(rows).flatten().to(images.device)
            out[k, ..., rows, :] = donor[..., rows, :]
        else:
            span = min(max(round((width[0] + (width[1] - width[0]) * float(fraction[k])) * w), 1), w - 1)
            columns = ((starts[k] + torch.arange(span)) % w).to(images.device)
            out[k, ..., columns] = donor[..., columns]
    return out


def photometric_jitter(
    images: Tensor,
    brightness: float,
    contrast: float,
    saturation: float,
    generator: torch.Generator | None = None,
    inplace: bool = False,
) -> Tensor:
    """Random brightness b, contrast c and saturation s factors in [1 − a, 1 + a] per image, clipped to [0, 1].

    Brightness scales x; contrast blends with the image mean m, saturation with the per-pixel gray g (both
    linear), so the three fold into one pass: out = b·c·(s·x + (1 − s)·g(x)) + b·(1 − c)·m(x).
    ``inplace`` overwrites ``images`` (no new multi-MB buffer).
    """
    b = images.shape[0]

    def factors(amount: float) -> Tensor:
        u = torch.rand(b, 1, 1, 1, generator=generator).to(images.device, images.dtype)
        return 1.0 + amount * (2.0 * u - 1.0)

    bright, contr, sat = factors(brightness), factors(contrast), factors(saturation)
    mean = images.mean(dim=(1, 2, 3), keepdim=True)
    r, g, b_ = images[:, :1], images[:, 1:2], images[:, 2:3]
    gray = torch.addcmul(torch.addcmul(r * 0.299, g, images.new_tensor(0.587)), b_, images.new_tensor(0.114))
    offset = torch.addcmul(bright * (1 - contr) * mean, gray, bright * contr * (1 - sat))  # B×1×H×W
    scale = bright * contr * sat
    if inplace:
        return images.mul_(scale).add_(offset).clamp_(0.0, 1.0)
    return torch.addcmul(offset, images, scale).clamp_(0.0, 1.0)
