"""ERP directions, tilting, LUTs and direction sampling (docs/conventions.md §1)."""

from __future__ import annotations

import functools
import math
import threading
from collections.abc import Iterator

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor

from upright.geometry.rotation import Angle, angles_as_tensors, nearest_rotation, rotation_matrix

# Above this many output pixels, `correct` works in row bands so that a 4096×8192 image needs no
# multi-GB direction tensor.
MAX_PIXELS_PER_BAND = 1 << 22
_EPS = 1e-12


def _device(device: torch.device | str | None) -> torch.device:
    return torch.device("cpu") if device is None else torch.device(device)


def _row_directions(h: int, w: int, row0: int, row1: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    """Directions of rows [row0, row1) of an h×w ERP, ``(row1−row0)×w×3``.

    The trigonometry is float64 on the 1-D axes; only the outer products are materialised, in ``dtype``.
    """
    lat = _latitudes(h, row0, row1, device)
    lon = _longitudes(w, device)
    cos_lat, sin_lat = torch.cos(lat).to(dtype)[:, None], torch.sin(lat).to(dtype)[:, None]
    cos_lon, sin_lon = torch.cos(lon).to(dtype)[None, :], torch.sin(lon).to(dtype)[None, :]
    return torch.stack([cos_lat * cos_lon, cos_lat * sin_lon, sin_lat.expand(-1, w)], -1)


def _latitudes(h: int, row0: int, row1: int, device: torch.device) -> Tensor:
    """Latitude of rows [row0, row1) of an h-row ERP (float64): the one place of the row convention."""
    i = torch.arange(row0, row1, device=device, dtype=torch.float64)
    return math.pi / 2 - (i + 0.5) / h * math.pi


def _longitudes(w: int, device: torch.device) -> Tensor:
    """Longitude of the w columns of an ERP (float64): the one place of the column convention."""
    j = torch.arange(w, device=device, dtype=torch.float64)
    return (j + 0.5) / w * (2 * math.pi) - math.pi


# The direction caches are keyed by inference mode too: a tensor made under torch.inference_mode (Lightning's
# validation and test loops, Corrector) cannot be saved for backward by a later training step.
@functools.lru_cache(maxsize=32)
def _directions(h: int, w: int, device: torch.device, dtype: torch.dtype, inference: bool) -> Tensor:
    return _row_directions(h, w, 0, h, device, dtype)


@functools.lru_cache(maxsize=32)
def _directions_cf(h: int, w: int, device: torch.device, dtype: torch.dtype, inference: bool) -> Tensor:
    return _directions(h, w, device, dtype, inference).permute(2, 0, 1).reshape(3, h * w).contiguous()


def _cached_directions(h: int, w: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    return _directions(h, w, device, dtype, torch.is_inference_mode_enabled())


def _cached_directions_cf(h: int, w: int, device: torch.device, dtype: torch.dtype) -> Tensor:
    """The ERP directions channel-first, ``3×h·w`` (cached per size, device, dtype and inference mode)."""
    return _directions_cf(h, w, device, dtype, torch.is_inference_mode_enabled())


def erp_directions(
    h: int, w: int, *, device: torch.device | str | None = None, dtype: torch.dtype = torch.float32
) -> Tensor:
    """Unit direction of every ERP pixel centre, ``h×w×3`` (x at the centre column, z up).

    Cached per (h, w, device, dtype): treat the result as read-only.
    """
    if h < 1 or w < 1:
        raise ValueError(f"erp_directions: h and w must be positive, got h={h}, w={w}")
    return _cached_directions(int(h), int(w), _device(device), dtype)


def _column_lon(w: int, device: torch.device, dtype: torch.dtype) -> tuple[Tensor, Tensor]:
    lon = _longitudes(w, device)
    return torch.cos(lon).to(dtype), torch.sin(lon).to(dtype)


def from_column_frames(local: Tensor) -> Tensor:
    """Vectors given in each ERP column's own frame → the camera frame, ``B×3×h×w`` → ``B×3×h×w``.

    The frame of column j is the camera frame turned about z by that column's longitude, ``Rz(lon_j)``: its x
    axis points at the column's equator pixel, z stays up. So ``from_column_frames(column_directions(h, w))``
    is :func:`erp_directions` (channel-first). A map that moves with a yaw of the image (what a network with
    circular padding computes) is yaw-equivariant in this frame.
    """
    if local.ndim != 4 or local.shape[1] != 3:
        raise ValueError(f"from_column_frames: expected B×3×h×w vectors, got {tuple(local.shape)}")
    cos, sin = _column_lon(local.shape[-1], local.device, local.dtype)
    x, y, z = local.unbind(1)
    return torch.stack([cos * x - sin * y, sin * x + cos * y, z], dim=1)


def to_column_frames(vectors: Tensor) -> Tensor:
    """Inverse of :func:`from_column_frames`: camera-frame vectors ``B×3×h×w`` in each column's frame."""
    if vectors.ndim != 4 or vectors.shape[1] != 3:
        raise ValueError(f"to_column_frames: expected B×3×h×w vectors, got {tuple(vectors.shape)}")
    cos, sin = _column_lon(vectors.shape[-1], vectors.device, vectors.dtype)
    x, y, z = vectors.unbind(1)
    return torch.stack([cos * x + sin * y, -sin * x + cos * y, z], dim=1)


def column_directions(
    h: int, w: int, *, device: torch.device | str | None = None, dtype: torch.dtype = torch.float32
) -> Tensor:
    """Pixel directions in their column's frame, ``3×h×w``: ``(cos lat_i, 0, sin lat_i)`` in every column.

    Cached per (h, w, device, dtype), like :func:`erp_directions` (the LUT decoder reads it every step):
    treat the result as read-only.
    """
    return _column_directions(int(h), int(w), _device(device), dtype, torch.is_inference_mode_enabled())


@functools.lru_cache(maxsize=32)
def _column_directions(h: int, w: int, device: torch.device, dtype: torch.dtype, inference: bool) -> Tensor:
    lat = _latitudes(h, 0, h, device)
    col = torch.stack([torch.cos(lat), torch.zeros_like(lat), torch.sin(lat)]).to(dtype)  # 3×h
    return col[:, :, None].expand(3, h, w).contiguous()


def _lon_lat(x: Tensor, y: Tensor, z: Tensor) -> tuple[Tensor, Tensor]:
    if x.requires_grad or y.requires_grad or z.requires_grad:
        # atan2(0, 0) and hypot(0, 0) have no gradient; nudge exact pole directions off the axis.
        x = torch.where(x * x + y * y > _EPS, x, torch.full_like(x, math.sqrt(_EPS)))
    return torch.atan2(y, x), torch.atan2(z, torch.hypot(x, y))


def directions_to_pixels(dirs: Tensor, h: int, w: int) -> tuple[Tensor, Tensor]:
    """Fractional 0-based pixel coordinates (row i, column j) of directions ``...×3`` in an h×w ERP.

    Inverse of :func:`erp_directions`: pixel centres map to integers. j lies in [−0.5, w − 0.5] (wrapping),
    i in [−0.5, h − 0.5]. Any non-zero norm is accepted; the poles are handled without NaN gradients.
    """
    lon, lat = _lon_lat(*dirs.unbind(-1))
    j = (lon + math.pi) / (2 * math.pi) * w - 0.5
    i = (math.pi / 2 - lat) / math.pi * h - 0.5
    return i, j


def direction_grid(dirs: Tensor, out_shape: tuple[int, int], h: int, w: int) -> Tensor:
    """grid_sample grid (B×h′×w′×2) into the column-padded h×w ERP for directions ``dirs`` (B×3×N,
    channel-first so that x, y, z are contiguous; N = h′·w′)."""
    if h < 2:
        raise ValueError(f"sampling needs an ERP at least 2 pixels high, got height {h}")
    lon, lat = _lon_lat(dirs[:, 0], dirs[:, 1], dirs[:, 2])
    # With align_corners=True, padded column j + 1 sits at gx = (j + 1)/(W + 1)·2 − 1, row i at i/(H − 1)·2 − 1.
    # Substituting j = (lon + π)/2π·W − 0.5 and i = (π/2 − lat)/π·H − 0.5, the offsets cancel:
    gx = lon.mul_(w / (math.pi * (w + 1)))  # in place: big fresh CPU buffers cost page faults
    gy = lat.mul_(-2 * h / (math.pi * (h - 1)))
    if gx.dtype in (torch.float32, torch.float64):
        grid = torch.view_as_real(torch.complex(gx, gy))  # interleaves ~10× faster than torch.stack on CPU
    else:
        grid = torch.stack([gx, gy], dim=-1)
    return grid.view(dirs.shape[0], *out_shape, 2)


def sample_grid_wrapped(erp: Tensor, grid: Tensor) -> Tensor:
    """Bilinear ``grid_sample`` of an ERP whose longitude wraps and whose latitude clamps."""
    if grid.shape[0] != erp.shape[0]:
        grid = grid.expand(erp.shape[0], *grid.shape[1:])
    # One wrapped column on each side makes interpolation continuous across the ±180° seam; `border`
    # padding then clamps latitude at the poles instead of wrapping it.
    autograd = torch.is_grad_enabled() and (erp.requires_grad or grid.requires_grad)
    reuse = erp.device.type == "cpu" and not autograd and erp.numel() <= _MAX_REUSED_ELEMENTS
    padded = _wrap_columns(erp, reuse_buffer=reuse)
    return F.grid_sample(padded, grid, mode="bilinear", padding_mode="border", align_corners=True)


_MAX_REUSED_ELEMENTS = 1 << 25  # keep at most ~128 MB per cached buffer (a batch of 8 at 1024×2048)
_PAD_BUFFERS = threading.local()  # per thread, so concurrent callers never share a buffer


def _wrap_columns(erp: Tensor, reuse_buffer: bool = False) -> Tensor:
    """``erp`` (B×C×H×W) with its last column prepended and first column appended: B×C×H×(W+2)."""
    if not reuse_buffer:
        return torch.cat([erp[..., -1:], erp, erp[..., :1]], dim=-1)
    # Without autograd, reuse one buffer per shape: a fresh multi-MB CPU buffer costs more in page faults
    # than the copy itself. grid_sample returns a new tensor, so the buffer is free again right after.
    buffers: dict[tuple, Tensor] = _PAD_BUFFERS.__dict__.setdefault("by_shape", {})
    # An inference tensor (made under torch.inference_mode, e.g. Lightning's test loop) cannot be written
    # outside it: one buffer per mode.
    key = (*erp.shape, erp.dtype, erp.device, torch.is_inference_mode_enabled())
    buffer = buffers.get(key)
    if buffer is None:
        if len(buffers) >= 8:
            buffers.clear()
        buffer = buffers[key] = erp.new_empty(*erp.shape[:-1], erp.shape[-1] + 2)
    buffer[..., 1:-1].copy_(erp)
    buffer[..., :1].copy_(erp[..., -1:])
    buffer[..., -1:].copy_(erp[..., :1])
    return buffer


def release_pad_buffers(shape: tuple[int, ...] | None = None) -> None:
    """Drop this thread's cached column-padded buffers (of one input ``shape``, or all): a large image's
    buffer is worth freeing once it has been corrected."""
    buffers: dict[tuple, Tensor] = _PAD_BUFFERS.__dict__.get("by_shape", {})
    for key in [k for k in buffers if shape is None or tuple(k[: len(shape)]) == tuple(shape)]:
        del buffers[key]


def _sample(erp: Tensor, dirs: Tensor, out_shape: tuple[int, int]) -> Tensor:
    """Samples of ``erp`` (B×C×H×W) at directions ``dirs`` (B×3×N or 1×3×N) → B×C×h′×w′."""
    return sample_grid_wrapped(erp, direction_grid(dirs, out_shape, erp.shape[2], erp.shape[3]))


def sample_directions(erp: Tensor, dirs: Tensor) -> Tensor:
    """Sample ``erp`` (B×C×H×W) at directions ``dirs`` (B×3×h×w, any norm) → B×C×h×w.

    Bilinear and pixel-centre exact; longitude wraps across the seam, latitude clamps at the poles.
    ``dirs`` with batch 1 is broadcast over the image batch.
    """
    if erp.ndim != 4:
        raise ValueError(f"sample_directions: erp must be B×C×H×W, got shape {tuple(erp.shape)}")
    if dirs.ndim != 4 or dirs.shape[1] != 3 or dirs.shape[0] not in (1, erp.shape[0]):
        raise ValueError(
            f"sample_directions: dirs must be B×3×h×w with B in (1, {erp.shape[0]}), got {tuple(dirs.shape)}"
        )
    b, _, h, w = dirs.shape
    return _sample(erp, dirs.to(erp.dtype).reshape(b, 3, h * w), (h, w))


def _rotations_for(images: Tensor, pitch: Angle, roll: Angle) -> Tensor:
    """B×3×3 rotations on the device and dtype of ``images`` (B×C×H×W), angles broadcast over B."""
    p, r = angles_as_tensors(pitch, roll)
    rotation = rotation_matrix(p.to(images.device), r.to(images.device)).to(images.dtype).reshape(-1, 3, 3)
    b = images.shape[0]
    if rotation.shape[0] == 1:
        return rotation.expand(b, 3, 3)
    if rotation.shape[0] != b:
        raise ValueError(f"got {rotation.shape[0]} (pitch, roll) pairs for a batch of {b} images")
    return rotation


def tilt(upright: Tensor, pitch: Angle, roll: Angle) -> Tensor:
    """The image a camera tilted by (pitch, roll) degrees sees: ``tilted(d′) = upright(Rᵀ·d′)``.

    ``upright``: B×C×H×W; pitch, roll: float or Tensor[B]. Returns B×C×H×W.
    """
    b, _, h, w = upright.shape
    rotation = _rotations_for(upright, pitch, roll)  # B×3×3
    d = _cached_directions_cf(h, w, upright.device, upright.dtype)  # 3×HW
    return _sample(upright, rotation.transpose(1, 2) @ d, (h, w))  # sample at Rᵀ·d


def upright_lut(
    pitch: Angle,
    roll: Angle,
    h: int,
    w: int,
    *,
    device: torch.device | str | None = None,
    dtype: torch.dtype | None = None,
) -> Tensor:
    """LUT of the upright image: ``lut[:, :, i, j] = R·d(i, j)``, B×3×h×w, unit vectors.

    The direction in the tilted image that upright pixel (i, j) samples. Device and dtype follow the
    angle tensors unless given.
    """
    p, r = angles_as_tensors(pitch, roll)
    rotation = rotation_matrix(p, r).reshape(-1, 3, 3)
    device = rotation.device if device is None else torch.device(device)
    rotation = rotation.to(device=device, dtype=dtype or rotation.dtype)
    d = _cached_directions_cf(h, w, device, rotation.dtype)  # 3×hw
    return (rotation @ d).reshape(-1, 3, h, w)


def correct_bands(
    tilted: Tensor,
    pitch: Angle,
    roll: Angle,
    size: tuple[int, int] | None = None,
    *,
    max_pixels: int = MAX_PIXELS_PER_BAND,
) -> Iterator[tuple[int, int, Tensor]]:
    """:func:`correct` in row bands: yields ``(row0, row1, B×C×(row1−row0)×w)`` with at most ``max_pixels``
    output pixels per band, so that callers can consume (e.g. quantise and write) each band at once."""
    _, _, height, width = tilted.shape
    h, w = size if size is not None else (height, width)
    rotation = _rotations_for(tilted, pitch, roll)  # B×3×3
    rows_per_band = max(1, max_pixels // max(w, 1))
    for row0 in range(0, h, rows_per_band):
        row1 = min(h, row0 + rows_per_band)
        if row0 == 0 and row1 == h:
            d = _cached_directions_cf(h, w, tilted.device, tilted.dtype)
        else:
            d = _row_directions(h, w, row0, row1, tilted.device, tilted.dtype).reshape(-1, 3).T
        yield row0, row1, _sample(tilted, rotation @ d, (row1 - row0, w))  # sample at R·d


def correct(
    tilted: Tensor,
    pitch: Angle,
    roll: Angle,
    size: tuple[int, int] | None = None,
    *,
    max_pixels: int = MAX_PIXELS_PER_BAND,
) -> Tensor:
    """Angle compensation: the upright image ``upright(d) = tilted(R·d)``, at any resolution.

    ``tilted``: B×C×H×W; ``size``: output (h, w), default (H, W). Differentiable w.r.t. the image and the
    angles. Outputs above ``max_pixels`` are computed in row bands (:func:`correct_bands`) to bound memory.
    """
    bands = [band for _, _, band in correct_bands(tilted, pitch, roll, size, max_pixels=max_pixels)]
    return bands[0] if len(bands) == 1 else torch.cat(bands, dim=2)


def lut_rotation(lut: Tensor) -> Tensor:
    """The rotation R (B×3×3) best fitting a LUT (B×3×H×W ≈ R·d): area-weighted orthogonal Procrustes.

    Inverts :func:`upright_lut` exactly for a rotation LUT and projects a predicted (noisy) LUT onto the
    nearest rotation, weighting each pixel by its solid angle (cos lat).
    """
    b, _, h, w = lut.shape
    d = _cached_directions_cf(h, w, lut.device, lut.dtype)  # 3×N
    weight = torch.sqrt(d[0] ** 2 + d[1] ** 2)  # cos(lat)
    return nearest_rotation((lut.reshape(b, 3, -1) * weight) @ d.T)  # Σ w · lut · dᵀ, B×3×3


def _local_frames(h: int, device: torch.device, dtype: torch.dtype) -> tuple[Tensor, Tensor]:
    """(cos lat, sin lat) of the h rows, each ``h×1`` (the local frame of a pixel is its column's frame turned
    about the column's y axis by the latitude)."""
    lat = _latitudes(h, 0, h, device)
    return torch.cos(lat).to(dtype)[:, None], torch.sin(lat).to(dtype)[:, None]


def up_field(up: Tensor, h: int, w: int) -> Tensor:
    """The up vector seen from every pixel of an h×w ERP, in that pixel's local frame: ``B×3 → B×3×h×w``.

    The local frame of the pixel with direction d is (d, east, north): east = ẑ × d / |ẑ × d| (increasing
    longitude), north = d × east (towards the camera's zenith). Channel 0, u·d = sin(elevation of the pixel
    above the horizon), channels 1–2, u's tangent components, whose direction is where "up" points in the
    image at that pixel (what vertical edges there show). In an upright panorama every pixel sees
    (sin lat, 0, cos lat). :func:`up_from_field` inverts it.
    """
    if up.ndim != 2 or up.shape[1] != 3:
        raise ValueError(f"up_field: expected B×3 up vectors, got {tuple(up.shape)}")
    column = to_column_frames(up[:, :, None, None].expand(-1, 3, h, w))  # u in each column's frame
    cos_lat, sin_lat = _local_frames(h, up.device, up.dtype)
    a, b, c = column.unbind(1)
    return torch.stack([a * cos_lat + c * sin_lat, b, c * cos_lat - a * sin_lat], dim=1)


def up_from_field(field: Tensor, weights: Tensor | None = None, iterations: int = 3) -> Tensor:
    """The unit up vector of each B×3×h×w local-frame field (:func:`up_field`): every pixel's vector mapped back
    to the camera frame, then a Cauchy-weighted mean (solid angle × ``weights`` B×h×w, scale 10°). ``B×3``."""
    if field.ndim != 4 or field.shape[1] != 3:
        raise ValueError(f"up_from_field: expected a B×3×h×w field, got {tuple(field.shape)}")
    h, w = field.shape[-2:]
    cos_lat, sin_lat = _local_frames(h, field.device, field.dtype)
    f_d, f_e, f_n = field.unbind(1)
    column = torch.stack([f_d * cos_lat - f_n * sin_lat, f_e, f_d * sin_lat + f_n * cos_lat], dim=1)
    votes = F.normalize(from_column_frames(column), dim=1, eps=_EPS).flatten(2)  # B×3×hw
    base = cos_lat.expand(h, w).reshape(1, h * w)
    if weights is not None:
        base = base * weights.reshape(weights.shape[0], h * w)
    mean = F.normalize((votes * base[:, None]).sum(-1), dim=-1, eps=_EPS)
    scale = math.radians(10.0)
    for _ in range(iterations):
        angle = torch.acos((votes * mean[:, :, None]).sum(1).clamp(-1.0, 1.0))  # B×hw
        weight = base / (1.0 + (angle / scale) ** 2)
        mean = F.normalize((votes * weight[:, None]).sum(-1), dim=-1, eps=_EPS)
    return mean


def correct_array(
    image: np.ndarray,
    pitch: float,
    roll: float,
    *,
    device: torch.device | str = "cpu",
    band_pixels: int = MAX_PIXELS_PER_BAND,
) -> np.ndarray:
    """Angle compensation of one panorama array at its full resolution, in its own pixel format.

    ``image``: H×W or H×W×C (any C: gray, RGB, RGBA, …), uint8, uint16 or float (float32 is returned for float
    input; values are not clipped, so HDR radiance stays). Returns the same shape and integer type. Same maths as
    :func:`upright.geometry.correct` (``upright(d) = tilted(R·d)``, bilinear, longitude wrap, latitude clamp);
    every channel is resampled alike (alpha too, unpremultiplied). Integers are scaled to [0, 1], resampled in
    float32 (exact to rounding at 16 bits) and rounded back; each band of ``band_pixels`` output pixels goes
    straight into the result, so an 8192×4096 image needs one float32 copy of the input (plus its
    column-padded copy) and small bands.
    """
    pixels = np.asarray(image)
    if pixels.ndim not in (2, 3):
        raise ValueError(f"correct_array: expected an H×W or H×W×C image, got shape {pixels.shape}")
    integer = pixels.dtype.kind in "ui"
    if (integer and pixels.dtype not in (np.uint8, np.uint16)) or pixels.dtype.kind not in "uif":
        raise ValueError(f"correct_array: unsupported pixel type {pixels.dtype}")
    channels = pixels[..., None] if pixels.ndim == 2 else pixels
    h, w, c = channels.shape
    top = float(np.iinfo(pixels.dtype).max) if integer else 1.0
    device = torch.device(device)
    source = channels if pixels.dtype != np.float64 else channels.astype(np.float32)  # torch reads uint8/16, float32
    tilted = torch.empty((1, c, h, w), dtype=torch.float32, device=device)
    tilted.copy_(torch.from_numpy(np.ascontiguousarray(source)).to(device).permute(2, 0, 1)[None])
    if integer:
        tilted.mul_(1.0 / top)
    out = np.empty(channels.shape, dtype=pixels.dtype if integer else np.float32)
    with torch.no_grad():
        for row0, row1, band in correct_bands(tilted, float(pitch), float(roll), max_pixels=band_pixels):
            band = band[0]  # C×rows×w
            if pixels.dtype == np.uint8:
                band = band.clamp_(0, 1).mul_(255.0).round_().to(torch.uint8)
            elif integer:
                band = band.clamp_(0, 1).mul_(top).round_()
            out[row0:row1] = band.permute(1, 2, 0).cpu().numpy()  # numpy casts a rounded float band exactly
    _release_pad_buffer(tilted)
    return out[..., 0] if pixels.ndim == 2 else out


#: the name of :func:`correct_array` for its first case, uint8 H×W×3 RGB (kept for callers of earlier releases)
correct_uint8 = correct_array


def _release_pad_buffer(erp: Tensor) -> None:
    """Drop the cached column-padded copy of a large image (one is kept per shape)."""
    if erp.numel() > MAX_PIXELS_PER_BAND:
        release_pad_buffers(tuple(erp.shape))
