"""Camera artefacts of real 360° captures, as a training augmentation of the TILTED image.

Real panoramas differ from clean renders in ways that carry no information about the tilt: JPEG blocks,
sensor noise, exposure and white balance, soft stitching, a tripod or the photographer's head at the
camera's nadir, stitching seams. They are applied to what the camera records (the tilted ERP), so the nadir
blob sits at the bottom rows of the tilted image, as it does in a real tilted capture, and is no cue to the
tilt. All functions take float B×3×H×W in [0, 1] and draw from an explicit ``torch.Generator``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor


def _uniform(n: int, low: float, high: float, generator: torch.Generator | None) -> Tensor:
    return low + (high - low) * torch.rand(n, generator=generator, dtype=torch.float64)


def exposure_white_balance(
    images: Tensor, stops: float, white_balance: float, generator: torch.Generator | None = None
) -> Tensor:
    """Scale each image by 2^U(−stops, stops) and each channel by U(1 − wb, 1 + wb) (in place), clipped."""
    b = images.shape[0]
    gain = torch.exp2(_uniform(b, -stops, stops, generator))[:, None]
    channel = _uniform(b * 3, 1.0 - white_balance, 1.0 + white_balance, generator).view(b, 3)
    factor = (gain * channel).to(images.device, images.dtype).view(b, 3, 1, 1)
    return images.mul_(factor).clamp_(0.0, 1.0)


def gaussian_blur(images: Tensor, sigma: Tensor) -> Tensor:
    """Separable Gaussian blur with one σ (pixels) per image; longitude wraps, latitude replicates."""
    out = images.clone()
    for k, s in enumerate(sigma.tolist()):
        if s < 0.3:
            continue
        radius = max(1, int(math.ceil(2.5 * s)))
        x = torch.arange(-radius, radius + 1, dtype=images.dtype, device=images.device)
        kernel = torch.exp(-0.5 * (x / s) ** 2)
        kernel = kernel / kernel.sum()
        image = images[k : k + 1]
        image = F.pad(image, (radius, radius, 0, 0), mode="circular")
        image = F.conv2d(image, kernel.view(1, 1, 1, -1).expand(3, 1, 1, -1), groups=3)
        image = F.pad(image, (0, 0, radius, radius), mode="replicate")
        out[k : k + 1] = F.conv2d(image, kernel.view(1, 1, -1, 1).expand(3, 1, -1, 1), groups=3)
    return out


def sensor_noise(images: Tensor, max_std: float, generator: torch.Generator | None = None) -> Tensor:
    """Signal-dependent noise: σ² = σ_r² + σ_s²·x with σ_r, σ_s ~ U(0, max_std) per image, clipped."""
    b = images.shape[0]
    read = _uniform(b, 0.0, max_std, generator).to(images.device, images.dtype).view(b, 1, 1, 1)
    shot = _uniform(b, 0.0, max_std, generator).to(images.device, images.dtype).view(b, 1, 1, 1)
    std = torch.sqrt(read**2 + shot**2 * images)
    noise = torch.randn(images.shape, generator=generator).to(images.device, images.dtype)
    return (images + std * noise).clamp_(0.0, 1.0)


def jpeg(images: Tensor, quality: Tensor) -> Tensor:
    """JPEG round trip (OpenCV, 4:2:0) of each image at its quality (an integer 1–100 per image)."""
    out = torch.empty_like(images)
    for k, q in enumerate(quality.tolist()):
        array = images[k].mul(255.0).round_().clamp_(0, 255).to(torch.uint8).permute(1, 2, 0).cpu().numpy()
        ok, data = cv2.imencode(".jpg", np.ascontiguousarray(array[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(q)])
        decoded = cv2.imdecode(data, cv2.IMREAD_COLOR)[..., ::-1] if ok else array
        out[k] = torch.from_numpy(np.ascontiguousarray(decoded)).permute(2, 0, 1).to(images.device, images.dtype)
    return out.div_(255.0)


def nadir_blob(images: Tensor, max_radius_deg: float, generator: torch.Generator | None = None) -> Tensor:
    """Cover the camera's nadir cap (the bottom rows) with a dark, irregular blob: a tripod, a monopod or the
    photographer's head. Its angular radius is U(radius/3, radius) with a wavy edge, its colour a dark grey."""
    b, _, h, w = images.shape
    out = images.clone()
    lat = (torch.arange(h, dtype=images.dtype) + 0.5) / h * 180.0 - 90.0  # −90 at the top row … +90 bottom
    lon = torch.linspace(0.0, 2 * math.pi, w + 1, dtype=images.dtype)[:-1]
    radius = _uniform(b, max_radius_deg / 3.0, max_radius_deg, generator)
    for k in range(b):
        phase = float(torch.rand(1, generator=generator)) * 2 * math.pi
        wobble = 1.0 + 0.25 * torch.sin(2 * lon + phase) + 0.1 * torch.sin(5 * lon + 2 * phase)
        edge = 90.0 - float(radius[k]) * wobble  # 1×W: the blob covers rows whose (flipped) latitude > edge
        alpha = ((lat[:, None] - edge[None, :]) / 1.5).sigmoid().to(images.device)  # soft edge, H×W
        colour = 0.05 + 0.3 * torch.rand(3, 1, 1, generator=generator).to(images.device, images.dtype)
        out[k] = images[k] * (1 - alpha) + colour * alpha
    return out


def stitching_seam(images: Tensor, max_shift: int, generator: torch.Generator | None = None) -> Tensor:
    """One vertical stitching seam per image: the columns on one side of a random longitude (a band of
    random width) are shifted by 1…``max_shift`` rows and slightly re-exposed, leaving a discontinuity."""
    b, _, h, w = images.shape
    out = images.clone()
    for k in range(b):
        start = int(torch.randint(0, w, (1,), generator=generator))
        width = int(torch.randint(max(1, w // 16), max(2, w // 3), (1,), generator=generator))
        shift = int(torch.randint(1, max_shift + 1, (1,), generator=generator)) * (1 if torch.rand(1) < 0.5 else -1)
        gain = 1.0 + 0.08 * (2 * float(torch.rand(1, generator=generator)) - 1)
        columns = (torch.arange(width) + start) % w
        band = images[k][:, :, columns]
        out[k][:, :, columns] = torch.roll(band, shift, dims=1).mul_(gain).clamp_(0.0, 1.0)
    return out


@dataclass
class CameraArtefacts:
    """Random camera artefacts on the tilted training image; each applied to a sample with its probability.

    Args:
        probability: chance of each artefact per image (0 disables all).
        exposure_stops: exposure change of up to ± this many stops.
        white_balance: per-channel gain change of up to ± this fraction.
        blur_sigma: Gaussian blur σ up to this many pixels of the network input.
        noise_std: read and shot noise σ up to this value.
        jpeg_quality: JPEG quality drawn in [jpeg_quality, 95].
        nadir_radius_deg: tripod / photographer blob radius up to this many degrees (0 disables).
        seam_shift: stitching seam offset up to this many rows (0 disables).
    """

    probability: float = 0.0
    exposure_stops: float = 0.7
    white_balance: float = 0.1
    blur_sigma: float = 1.0
    noise_std: float = 0.03
    jpeg_quality: int = 30
    nadir_radius_deg: float = 25.0
    seam_shift: int = 2

    @property
    def active(self) -> bool:
        return self.probability > 0

    def __call__(self, images: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Artefacts on a float B×3×H×W batch in [0, 1] (a new tensor; the input is not modified)."""
        b, p = images.shape[0], self.probability

        def chosen() -> Tensor:
            return torch.nonzero(torch.rand(b, generator=generator) < p).flatten()

        out = images.clone()
        for step in ("exposure", "nadir", "seam", "blur", "noise", "jpeg"):
            idx = chosen()
            if idx.numel() == 0:
                continue
            part = out[idx]
            if step == "exposure":
                part = exposure_white_balance(part, self.exposure_stops, self.white_balance, generator)
            elif step == "nadir" and self.nadir_radius_deg > 0:
                part = nadir_blob(part, self.nadir_radius_deg, generator)
            elif step == "seam" and self.seam_shift > 0:
                part = stitching_seam(part, self.seam_shift, generator)
            elif step == "blur" and self.blur_sigma > 0:
                part = gaussian_blur(part, _uniform(idx.numel(), 0.0, self.blur_sigma, generator))
            elif step == "noise" and self.noise_std > 0:
                part = sensor_noise(part, self.noise_std, generator)
            elif step == "jpeg" and self.jpeg_quality < 100:
                quality = torch.randint(int(self.jpeg_quality), 96, (idx.numel(),), generator=generator)
                part = jpeg(part, quality)
            out[idx] = part
        return out
