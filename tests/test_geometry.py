"""Geometry conventions of docs/conventions.md §1; each test fails when its convention is broken."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from conftest import smooth_panorama

from upright.geometry import (
    column_directions,
    correct,
    correct_bands,
    cube_to_erp,
    directions_to_pixels,
    erp_directions,
    erp_to_cube,
    from_column_frames,
    lut_rotation,
    rotation_matrix,
    rotation_matrix_double,
    rotation_to_angles,
    sample_directions,
    tilt,
    to_column_frames,
    up_field,
    up_from_field,
    up_vector,
    up_vector_to_angles,
    upright_lut,
)

TILTS = [(0.0, 0.0), (30.0, 0.0), (0.0, 30.0), (45.0, -60.0), (89.0, 10.0), (-89.5, -45.0), (10.0, 89.0)]


def psnr(a: torch.Tensor, b: torch.Tensor) -> float:
    return float(-10 * torch.log10(((a - b) ** 2).mean()))


def numpy_rotation(p: float, r: float) -> np.ndarray:
    p, r = math.radians(p), math.radians(r)
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    return ry @ rx


def test_erp_directions_match_pixel_convention():
    h, w = 6, 12
    d = erp_directions(h, w, dtype=torch.float64).numpy()
    i, j = 1, 7
    lon = (j + 0.5) / w * 2 * math.pi - math.pi
    lat = math.pi / 2 - (i + 0.5) / h * math.pi
    expected = [math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)]
    np.testing.assert_allclose(d[i, j], expected, atol=1e-12)
    assert d[0, w // 2, 2] > 0.9 and d[-1, 0, 2] < -0.9  # z up at the top row
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, atol=1e-12)
    assert erp_directions(h, w) is erp_directions(h, w)  # cached per (shape, device, dtype)


def test_directions_to_pixels_inverts_erp_directions():
    d = erp_directions(8, 16, dtype=torch.float64)
    i, j = directions_to_pixels(d, 8, 16)
    rows, cols = torch.meshgrid(torch.arange(8.0), torch.arange(16.0), indexing="ij")
    torch.testing.assert_close(i, rows.double())
    torch.testing.assert_close(j, cols.double())


@pytest.mark.parametrize("pitch,roll", TILTS)
def test_rotation_is_eq17_and_orthonormal(pitch, roll):
    rotation = rotation_matrix(torch.tensor(pitch, dtype=torch.float64), torch.tensor(roll, dtype=torch.float64))
    np.testing.assert_allclose(rotation.numpy(), numpy_rotation(pitch, roll), atol=1e-12)
    np.testing.assert_allclose((rotation @ rotation.T).numpy(), np.eye(3), atol=1e-12)
    assert torch.linalg.det(rotation).item() == pytest.approx(1.0)
    np.testing.assert_allclose(rotation_to_angles(rotation).numpy(), [pitch, roll], atol=1e-9)
    up = up_vector(torch.tensor(pitch, dtype=torch.float64), torch.tensor(roll, dtype=torch.float64))
    np.testing.assert_allclose(up_vector_to_angles(up * 3.0).numpy(), [pitch, roll], atol=1e-6)
    double = rotation_matrix_double(pitch, roll)  # one answer's rotation, float64 numpy
    assert double.dtype == np.float64 and np.allclose(double, numpy_rotation(pitch, roll), atol=1e-12)


def test_rotation_identity_and_broadcasting():
    np.testing.assert_allclose(rotation_matrix(0.0, 0.0).numpy(), np.eye(3), atol=0)
    batch = rotation_matrix(torch.tensor([10.0, 20.0, 30.0]), 5.0)
    assert batch.shape == (3, 3, 3) and batch.dtype == torch.float32
    np.testing.assert_allclose(batch[1].numpy(), numpy_rotation(20.0, 5.0), atol=1e-6)


def _dot_image(h: int, w: int, direction: torch.Tensor) -> torch.Tensor:
    d = erp_directions(h, w, dtype=torch.float64)
    return torch.exp(400.0 * (d @ direction - 1.0))[None, None].expand(1, 3, h, w).contiguous()


def _brightest_direction(image: torch.Tensor) -> torch.Tensor:
    h, w = image.shape[-2:]
    d = erp_directions(h, w, dtype=image.dtype)
    weight = image[0, 0] ** 4 * torch.cos(torch.asin(d[..., 2]))  # solid-angle weighted centroid
    centroid = (weight[..., None] * d).sum((0, 1))
    return centroid / centroid.norm()


@pytest.mark.parametrize("pitch,roll", TILTS)
def test_tilt_moves_a_dot_from_x_to_Rx(pitch, roll):
    x = torch.tensor([math.cos(0.35) * math.cos(0.7), math.cos(0.35) * math.sin(0.7), math.sin(0.35)])
    x = x.double()
    tilted = tilt(_dot_image(128, 256, x), pitch, roll)
    seen = _brightest_direction(tilted)
    expected = rotation_matrix(torch.tensor(pitch).double(), torch.tensor(roll).double()) @ x
    angle = math.degrees(math.acos(min(float(seen @ expected), 1.0)))
    assert angle < 0.5, f"dot seen {angle:.2f}° away from R·x"


@pytest.mark.parametrize("pitch,roll", [(20.0, 30.0), (-60.0, 45.0), (85.0, -10.0)])
def test_correct_and_lut_recover_the_upright_image(pitch, roll):
    upright = smooth_panorama(128, 256)
    tilted = tilt(upright, pitch, roll)
    band = slice(16, -16)  # away from the poles
    by_angles = correct(tilted, pitch, roll)
    by_lut = sample_directions(tilted, upright_lut(pitch, roll, 128, 256))
    assert psnr(by_angles[..., band, :], upright[..., band, :]) >= 35
    assert psnr(by_lut[..., band, :], upright[..., band, :]) >= 35
    wrong_sign = correct(tilted, -pitch, -roll)
    assert psnr(wrong_sign[..., band, :], upright[..., band, :]) < 25


def test_lut_is_R_times_directions():
    pitch, roll = torch.tensor([12.0, -70.0]), torch.tensor([33.0, 80.0])
    lut = upright_lut(pitch, roll, 4, 8)
    assert lut.shape == (2, 3, 4, 8)
    d = erp_directions(4, 8)
    expected = torch.einsum("bij,hwj->bihw", rotation_matrix(pitch, roll), d)
    torch.testing.assert_close(lut, expected)
    assert float(lut.abs().max()) <= 1.0 + 1e-6


def test_correct_any_resolution_and_bands():
    upright = smooth_panorama(64, 128)
    tilted = tilt(upright, 25.0, -40.0)
    full = correct(tilted, 25.0, -40.0, size=(96, 192))
    banded = correct(tilted, 25.0, -40.0, size=(96, 192), max_pixels=192 * 7)
    assert full.shape == (1, 3, 96, 192)
    torch.testing.assert_close(full, banded)
    reference = smooth_panorama(96, 192)
    assert psnr(full[..., 12:-12, :], reference[..., 12:-12, :]) >= 33


def test_erp_to_cube_matches_py360convert():
    import py360convert  # the reference is part of the dev install (pyproject [dev]): never skipped

    image = smooth_panorama(64, 128)
    ours = erp_to_cube(image, 32)
    assert ours.shape == (1, 6, 3, 32, 32)
    reference = py360convert.e2c(image[0].permute(1, 2, 0).numpy(), 32, cube_format="list")
    for face in range(6):
        diff = np.abs(ours[0, face].permute(1, 2, 0).numpy() - reference[face]).mean()
        assert diff <= 2e-3, f"face {face}: mean |diff| {diff:.2e}"


def test_cube_round_trip():
    image = smooth_panorama(128, 256)
    back = cube_to_erp(erp_to_cube(image, 64), 128, 256)
    assert back.shape == image.shape
    assert float((back - image).abs().mean()) < 1e-3
    assert psnr(back, image) > 45


def test_seam_is_continuous_after_tilting():
    image = smooth_panorama(64, 128)
    tilted = tilt(image, 35.0, -50.0)
    seam = (tilted[..., 0] - tilted[..., -1]).abs().max()
    neighbours = (tilted[..., 1:] - tilted[..., :-1]).abs().amax()
    assert seam <= 1.5 * neighbours
    # A sample exactly on the ±180° meridian blends the first and last columns.
    h, w = image.shape[-2:]
    lat = math.pi / 2 - (torch.arange(h, dtype=torch.float64) + 0.5) / h * math.pi
    dirs = torch.stack([-torch.cos(lat), torch.zeros_like(lat), torch.sin(lat)])[None, :, :, None]
    on_seam = sample_directions(image.double(), dirs)[..., 0]
    torch.testing.assert_close(on_seam, (image[..., 0] + image[..., -1]).double() / 2)


def test_poles_never_wrap():
    h, w = 32, 64
    image = torch.zeros(1, 3, h, w)
    image[..., : h // 2, :] = 1.0  # bright sky, dark ground
    eps = 1e-4
    lon = torch.linspace(-math.pi, math.pi, 50)
    north = torch.stack([eps * torch.cos(lon), eps * torch.sin(lon), torch.ones_like(lon)])[None, :, None]
    south = north * torch.tensor([1.0, 1.0, -1.0]).view(1, 3, 1, 1)
    assert torch.all(sample_directions(image, north) == 1.0)
    assert torch.all(sample_directions(image, south) == 0.0)
    exact_pole = torch.tensor([0.0, 0.0, 1.0]).view(1, 3, 1, 1).requires_grad_()
    value = sample_directions(image, exact_pole)
    value.sum().backward()
    assert torch.isfinite(exact_pole.grad).all()
    tilted = tilt(image, 90.0, 0.0)  # pitched by 90°: the sky is in front, the ground behind
    assert float(tilted[0, 0, h // 2, w // 2]) == pytest.approx(1.0, abs=1e-6)
    assert float(tilted[0, 0, h // 2, 0]) == pytest.approx(0.0, abs=1e-6)


def test_follows_device_and_dtype_and_batches():
    image = smooth_panorama(16, 32, dtype=torch.float64).expand(3, 3, 16, 32)
    pitch, roll = torch.tensor([0.0, 10.0, -20.0], dtype=torch.float64), torch.tensor([5.0, 0.0, 60.0])
    tilted = tilt(image, pitch, roll)
    assert tilted.dtype == torch.float64 and tilted.shape == (3, 3, 16, 32)
    for k in range(3):
        torch.testing.assert_close(tilted[k : k + 1], tilt(image[:1], float(pitch[k]), float(roll[k])))
    assert erp_to_cube(image, 8).dtype == torch.float64
    with pytest.raises(ValueError, match="pairs for a batch"):
        tilt(image, torch.tensor([1.0, 2.0]), 0.0)


def test_gradients_reach_pitch_and_roll():
    image = smooth_panorama(8, 16, dtype=torch.float64)
    angles = torch.tensor([17.0, -23.0], dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda a: tilt(image, a[:1], a[1:]), (angles,))
    assert torch.autograd.gradcheck(lambda a: correct(image, a[:1], a[1:]), (angles,))
    assert torch.autograd.gradcheck(lambda a: upright_lut(a[:1], a[1:], 4, 8), (angles,))
    image = image.clone().requires_grad_()
    assert torch.autograd.gradcheck(lambda x: tilt(x, 17.0, -23.0), (image,))


def test_lut_rotation_inverts_upright_lut_and_projects_noise():
    pitch, roll = torch.tensor([12.0, -70.0, 89.0]), torch.tensor([33.0, 80.0, -5.0])
    lut = upright_lut(pitch, roll, 32, 64)
    torch.testing.assert_close(lut_rotation(lut), rotation_matrix(pitch, roll), atol=1e-5, rtol=0)
    noisy = lut + 0.05 * torch.randn(lut.shape, generator=torch.Generator().manual_seed(0))
    angles = rotation_to_angles(lut_rotation(noisy))
    assert (angles - torch.stack([pitch, roll], 1)).abs().max() < 0.5


def test_correct_bands_cover_the_image_in_order():
    tilted = tilt(smooth_panorama(32, 64), 10.0, 20.0)
    bands = list(correct_bands(tilted, 10.0, 20.0, max_pixels=64 * 5))
    assert [(r0, r1) for r0, r1, _ in bands] == [(r, min(32, r + 5)) for r in range(0, 32, 5)]
    torch.testing.assert_close(torch.cat([b for _, _, b in bands], dim=2), correct(tilted, 10.0, 20.0))


def test_column_frames_against_a_numpy_reference():
    h, w = 6, 12
    vectors = torch.randn(2, 3, h, w, dtype=torch.float64)
    lon = (np.arange(w) + 0.5) / w * 2 * np.pi - np.pi  # the column convention, written out
    zero, one = np.zeros_like(lon), np.ones_like(lon)
    rz = np.stack([[np.cos(lon), -np.sin(lon), zero], [np.sin(lon), np.cos(lon), zero], [zero, zero, one]])
    expected = np.einsum("abj,nbij->naij", rz, vectors.numpy())
    np.testing.assert_allclose(from_column_frames(vectors).numpy(), expected, atol=1e-12)
    torch.testing.assert_close(to_column_frames(from_column_frames(vectors)), vectors)
    # every column's frame sees its own pixels in the x-z plane; mapped back they are the ERP directions
    d = erp_directions(h, w, dtype=torch.float64).permute(2, 0, 1)
    local = column_directions(h, w, dtype=torch.float64)
    assert local[1].abs().max() == 0 and torch.allclose(local[:, :, 0], local[:, :, -1])
    torch.testing.assert_close(from_column_frames(local[None])[0], d)
    with pytest.raises(ValueError, match="B×3×h×w"):
        from_column_frames(torch.zeros(3, h, w))


def test_directions_first_made_in_inference_mode_still_train():
    # Lightning validates (under torch.inference_mode) before it trains: the cached directions made then
    # must not end up in a later autograd graph.
    h, w = 6, 12
    with torch.inference_mode():
        upright_lut(torch.zeros(1), torch.zeros(1), h, w)
        correct(torch.rand(1, 3, h, w), 0.0, 0.0)
        column_directions(h, w)
    angle = torch.zeros(1, requires_grad=True)
    (upright_lut(angle, angle, h, w).sum() + correct(torch.rand(1, 3, h, w), angle, angle).sum()).backward()
    local = torch.rand(1, 3, h, w, requires_grad=True)
    (from_column_frames(local * column_directions(h, w)).sum()).backward()
    assert angle.grad is not None and local.grad is not None


@pytest.mark.parametrize(("pitch", "roll"), TILTS)
def test_up_field_is_the_up_vector_in_each_pixels_local_frame(pitch: float, roll: float) -> None:
    # numpy reference: at pixel (lat, lon), d = (cos lat cos lon, cos lat sin lon, sin lat),
    # east = (−sin lon, cos lon, 0), north = (−sin lat cos lon, −sin lat sin lon, cos lat).
    h, w = 6, 12
    u = numpy_rotation(pitch, roll) @ np.array([0.0, 0.0, 1.0])
    lat = math.pi / 2 - (np.arange(h) + 0.5) / h * math.pi
    lon = (np.arange(w) + 0.5) / w * 2 * math.pi - math.pi
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    d = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], -1)
    east = np.stack([-np.sin(lo), np.cos(lo), np.zeros_like(lo)], -1)
    north = np.stack([-np.sin(la) * np.cos(lo), -np.sin(la) * np.sin(lo), np.cos(la)], -1)
    expected = np.stack([d @ u, east @ u, north @ u])
    field = up_field(torch.tensor(u[None]), h, w)[0].numpy()
    np.testing.assert_allclose(field, expected, atol=1e-12)
    recovered = up_from_field(torch.tensor(field[None]))[0].numpy()
    np.testing.assert_allclose(recovered, u, atol=1e-9)


def test_up_from_field_outvotes_a_corrupted_region() -> None:
    u = up_vector(torch.tensor([25.0]), torch.tensor([-40.0])).double()
    field = up_field(u, 16, 32)
    field[:, :, 2:6, 4:12] = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)[:, None, None]  # 1/16 wrong
    plain = up_from_field(field, iterations=0)
    robust = up_from_field(field)
    error = lambda v: math.degrees(math.acos(float((v * u).sum().clamp(-1, 1))))  # noqa: E731
    assert error(robust) < 0.1 < error(plain)


def test_geometry_benchmark_runs_on_the_device_it_names(tmp_path) -> None:
    import argparse
    import json

    from upright.benchmarks import geometry as bench

    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    argv = ["--height", "32", "--batch", "2", "--repeats", "1", "--pipeline-files", "2", "--workers", "0"]
    args = parser.parse_args([*argv, "--device", "cpu", "--json", str(tmp_path / "geometry.json")])
    result = bench.run(args)
    saved = json.loads((tmp_path / "geometry.json").read_text())
    assert saved["device"] == "cpu" and saved["height"] == 32
    for key in ("tilt", "erp_to_cube", "batch_transform", "pipeline"):
        assert result[key] > 0 and saved["images_per_second"][key] == result[key]


def test_geometry_benchmark_interleaves_each_row_with_its_reference(tmp_path) -> None:
    import argparse
    import json

    from upright.benchmarks import geometry as bench

    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    argv = ["--height", "32", "--batch", "2", "--repeats", "3", "--pipeline-files", "2", "--workers", "0"]
    bench.run(parser.parse_args([*argv, "--json", str(tmp_path / "g.json")]))
    saved = json.loads((tmp_path / "g.json").read_text())
    assert saved["method"] == "interleaved, 3 rounds"
    for pair in ("tilt/equilib_torch", "erp_to_cube/py360convert_e2c", "tilt/cv2_remap_uint8"):
        stats = saved["ratios"][pair]
        assert stats["rounds"] == 3 and stats["min"] <= stats["q25"] <= stats["median"] <= stats["q75"] <= stats["max"]
    assert bench.ratio_stats([1.0, 1.0, 2.0], [2.0, 4.0, 2.0])["median"] == 2.0  # reference seconds / ours
