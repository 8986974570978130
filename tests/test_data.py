"""Data pipeline: tilt sampling, datasets (folder, split lists), the official conventions, batch transform."""

from __future__ import annotations

import functools
import logging
import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from conftest import smooth_panorama
from scipy.ndimage import map_coordinates

from upright.data import (
    Augmentation,
    BatchTransform,
    Corruption,
    FolderPanoramas,
    PanoramaDataModule,
    SplitListPanoramas,
    TiltSampler,
    load_panorama,
    official_lut_angles,
    read_manifest,
    read_split,
    write_manifest,
)
from upright.data.corruptions import gaussian_noise, mosaic_occlusion
from upright.data.io import PanoramaError
from upright.data.official import OFFICIAL_PI, official_sphere_grid
from upright.geometry import tilt, upright_lut


def to_uint8(image: torch.Tensor) -> np.ndarray:
    return (image[0].permute(1, 2, 0).numpy() * 255 + 0.5).astype(np.uint8)


def write_rgb(path, rgb: np.ndarray) -> None:
    assert cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))


# --- tilts -------------------------------------------------------------------------------------------


def test_fixed_tilts_depend_only_on_seed_and_index():
    sampler = TiltSampler(max_pitch=30, max_roll=60, seed=7)
    forward = [sampler(i) for i in range(50)]
    backward = [sampler(i) for i in reversed(range(50))][::-1]
    assert forward == backward
    assert TiltSampler(seed=8)(3) != TiltSampler(seed=7)(3)
    pitch, roll = np.array(forward).T
    assert np.abs(pitch).max() <= 30 and np.abs(roll).max() <= 60
    assert np.abs(roll).max() > 40  # spans the range


def test_fresh_tilts_are_uniform_and_integer_option():
    torch.manual_seed(0)
    draws = np.array([TiltSampler()(0) for _ in range(4000)])
    assert np.abs(draws).max() <= 90
    assert abs(draws.mean()) < 3 and abs(draws.std() - 90 / math.sqrt(3)) < 2  # uniform on ±90
    assert abs(np.corrcoef(draws.T)[0, 1]) < 0.05
    integers = [TiltSampler(integer=True, seed=1)(i) for i in range(20)]
    assert all(float(p).is_integer() and float(r).is_integer() for p, r in integers)
    # Integers are uniform: the end values ±3 get the same mass as the interior ones (not half).
    small = np.array([TiltSampler(3, 3, integer=True, seed=2)(i) for i in range(14000)])
    counts = np.array([(small[:, 0] == v).sum() for v in range(-3, 4)])
    assert counts.min() > 1700 and counts.max() < 2300, counts
    with pytest.raises(ValueError, match="max_pitch"):
        TiltSampler(max_pitch=120)


def test_manifest_round_trip_and_no_silent_overwrite(tmp_path):
    rows = [(0, "a.jpg", 1.5, -2.25), (1, "b.jpg", 89.0, 0.0)]
    path = write_manifest(tmp_path / "tilts_test.csv", rows)
    assert read_manifest(path) == rows
    write_manifest(path, rows)  # identical content is fine
    with pytest.raises(FileExistsError, match="different tilts"):
        write_manifest(path, [(0, "a.jpg", 0.0, 0.0)])
    assert read_manifest(path) == rows


# --- folders and bad files ---------------------------------------------------------------------------


@pytest.fixture
def folder(tmp_path):
    image = to_uint8(smooth_panorama(32, 64))
    root = tmp_path / "panos"
    (root / "sub").mkdir(parents=True)
    write_rgb(root / "good.jpg", image)
    write_rgb(root / "sub" / "good.png", image)
    cv2.imwrite(str(root / "gray.png"), cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    bgr = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    cv2.imwrite(str(root / "deep.png"), bgr.astype(np.uint16) * 257)
    cv2.imwrite(str(root / "alpha.png"), np.dstack([bgr, np.full(image.shape[:2], 255, np.uint8)]))
    write_rgb(root / "square.jpg", image[:, :32])
    (root / "empty.jpg").write_bytes(b"")
    (root / "corrupt.jpg").write_bytes(b"\xff\xd8 this is not a jpeg")
    return root


def test_folder_reads_every_format_and_skips_bad_files_once(folder, caplog):
    dataset = FolderPanoramas(folder, height=16, tilts=TiltSampler(seed=0))
    assert len(dataset) == 8
    with caplog.at_level(logging.WARNING):
        items = [dataset[i] for i in range(len(dataset))] + [dataset[i] for i in range(len(dataset))]
    assert all(item["upright"].shape == (3, 16, 32) and item["upright"].dtype == torch.uint8 for item in items)
    messages = [r.getMessage() for r in caplog.records]
    for name, problem in [
        ("square.jpg", "not a 2:1"),
        ("empty.jpg", "empty file"),
        ("corrupt.jpg", "corrupt"),
    ]:
        hits = [m for m in messages if name in m]
        assert len(hits) == 1 and problem in hits[0], (name, messages)
    good = {item["source"] for item in items}
    assert not any(bad in s for s in good for bad in ("square", "empty", "corrupt"))
    gray = load_panorama(folder / "gray.png")
    assert gray.shape == (32, 64, 3) and np.all(gray[..., 0] == gray[..., 1])
    reference = load_panorama(folder / "sub" / "good.png").astype(int)
    for name in ("deep.png", "alpha.png"):
        assert np.abs(load_panorama(folder / name).astype(int) - reference).max() <= 1, name


def test_folder_of_only_bad_files_raises_naming_it(tmp_path):
    (tmp_path / "x.jpg").write_bytes(b"nope")
    dataset = FolderPanoramas(tmp_path, height=16)
    with pytest.raises(RuntimeError, match=str(tmp_path)):
        dataset[0]
    with pytest.raises(FileNotFoundError, match="missing: no such directory"):
        FolderPanoramas(tmp_path / "missing", height=16)
    (tmp_path / "empty_dir").mkdir()
    with pytest.raises(FileNotFoundError, match="empty_dir: no images"):
        FolderPanoramas(tmp_path / "empty_dir", height=16)
    with pytest.raises(PanoramaError, match="tiny.png.*too small"):
        cv2.imwrite(str(tmp_path / "tiny.png"), np.zeros((4, 8, 3), np.uint8))
        load_panorama(tmp_path / "tiny.png")


def test_real_panorama_dev_split(shared_dir):
    root = shared_dir / "data" / "real_panoramas"
    names = read_split(root / "SPLITS.md", "dev")
    assert len(names) == 22 and "aframe_01" in names
    dataset = FolderPanoramas(root, height=32, split_file=root / "SPLITS.md", split="dev")
    assert len(dataset) == 22
    assert dataset[0]["upright"].shape == (3, 32, 64)


def test_cross_validation_folds_are_balanced_stable_and_order_free(tmp_path):
    import hashlib
    from pathlib import Path

    from upright.data.io import cross_validation_files, cross_validation_folds

    files = [Path(f"/data/{name}.jpg") for name in ("b", "a", "c", "e", "d", "g", "f")]
    folds = cross_validation_folds(files, 3)
    assert sorted(folds.count(k) for k in range(3)) == [2, 2, 3]
    # the reference: ranked by the SHA-1 of the name, dealt out in turn
    ranked = sorted(files, key=lambda f: hashlib.sha1(f.stem.encode()).hexdigest())
    assert {f: k for f, k in zip(files, folds, strict=True)} == {f: i % 3 for i, f in enumerate(ranked)}
    shuffled = files[::-1]
    assert dict(zip(shuffled, cross_validation_folds(shuffled, 3), strict=True)) == dict(zip(files, folds, strict=True))
    for k in range(3):
        train, held_out = (cross_validation_files(files, 3, k, keep) for keep in ("train", "held_out"))
        assert sorted(train + held_out) == sorted(files) and not set(train) & set(held_out)
        assert train == [f for f in files if f in train]  # the given order is kept
    with pytest.raises(ValueError, match="at least 2 folds"):
        cross_validation_folds(files, 1)
    with pytest.raises(ValueError, match="fold 3 is not one of the 3 folds"):
        cross_validation_files(files, 3, 3)
    with pytest.raises(ValueError, match="keep='test'"):
        cross_validation_files(files, 3, 0, "test")


def test_a_cross_validation_trains_on_every_fold_but_the_one_it_scores(tmp_path, monkeypatch):
    from PIL import Image

    from upright.benchmarks.real import _split_files

    for k in range(7):
        Image.fromarray(np.full((8, 16, 3), 10 * k, np.uint8)).save(tmp_path / f"pano_{k}.png")
    held_out = set()
    for fold in range(3):
        train = {Path(f) for f in FolderPanoramas(tmp_path, height=8, cv_folds=3, cv_fold=fold).files}
        scored = set(_split_files(tmp_path, f"fold:{fold}/3"))
        assert not train & scored and len(train | scored) == 7
        held_out |= scored
    assert len(held_out) == 7  # every panorama is scored once
    with pytest.raises(ValueError, match="fold 5 is not one of the 3"):
        FolderPanoramas(tmp_path, height=8, cv_folds=3, cv_fold=5)
    # the textures of the synthetic scenes come from the training folds only; a bad fold fails at once
    from upright.data import SyntheticPanoramas, datasets

    read = []
    load = datasets.load_panorama
    monkeypatch.setattr(
        datasets, "load_panorama", lambda path, height=None: read.append(Path(path)) or load(path, height)
    )
    options = {"texture_roots": [tmp_path], "texture_probability": 1.0, "texture_cv_folds": 3}
    scenes = SyntheticPanoramas(length=2, height=16, texture_cv_fold=0, **options)
    assert scenes.source(0).endswith(":textures1:without-fold0of3")
    scenes.texture_bank()
    assert set(read) == set(_split_files(tmp_path, "all")) - set(_split_files(tmp_path, "fold:0/3"))
    with pytest.raises(ValueError, match="fold 3 is not one of the 3"):
        SyntheticPanoramas(length=2, texture_cv_fold=3, **options)


# --- the authors' conventions ------------------------------------------------------------------------


def official_rotation(pitch: float, roll: float) -> np.ndarray:
    """Their R = Rx(roll)·Ry(pitch), standard right-handed matrices, in their own frame."""
    p, r = math.radians(pitch), math.radians(roll)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    return rx @ ry


def official_lut(pitch: float, roll: float, h: int, w: int) -> np.ndarray:
    """Their LUT: R⁻¹·s on their 1-based, left-edge-origin grid (H×W×3)."""
    return official_sphere_grid(h, w) @ np.linalg.inv(official_rotation(pitch, roll)).T


def official_tilt(upright: np.ndarray, pitch: float, roll: float) -> np.ndarray:
    """Their tilted image, tilted(v) = upright(R·v), sampled with their pixel conventions (H×W×C)."""
    h, w = upright.shape[:2]
    v = official_sphere_grid(h, w) @ official_rotation(pitch, roll).T
    theta = np.arccos(np.clip(v[..., 2], -1, 1))
    phi = np.mod(np.arctan2(v[..., 1], v[..., 0]), 2 * OFFICIAL_PI)
    x, y = phi * w / (2 * OFFICIAL_PI) - 1, theta * h / OFFICIAL_PI - 1  # 1-based → array index
    channels = [
        map_coordinates(upright[..., c], [np.clip(y, 0, h - 1), x], order=1, mode="grid-wrap")
        for c in range(upright.shape[2])
    ]
    return np.stack(channels, -1)


@pytest.mark.parametrize("pitch,roll", [(0, 0), (23, -41), (-67, 12), (90, -90), (5, 88)])
def test_official_lut_converts_to_ours_with_labels_unchanged(pitch, roll):
    lut = official_lut(pitch, roll, 32, 64)
    p, r = official_lut_angles(lut)
    assert p == pytest.approx(pitch, abs=0.05) and r == pytest.approx(roll, abs=0.05)
    ours = upright_lut(p, r, 32, 64)[0].permute(1, 2, 0).numpy()
    # Same pixels, x and y negated, up to their half-pixel grid offset.
    flipped = lut * np.array([-1.0, -1.0, 1.0])
    assert np.abs(ours - flipped).max() < 0.1


def test_official_tilted_images_match_ours():
    upright = smooth_panorama(64, 128, dtype=torch.float64)
    band = slice(8, -8)
    for pitch, roll in [(23, -41), (-67, 12), (40, 75)]:
        theirs = official_tilt(upright[0].permute(1, 2, 0).numpy(), pitch, roll)
        ours = tilt(upright, float(pitch), float(roll))[0].permute(1, 2, 0).numpy()
        mse = ((theirs - ours)[band] ** 2).mean()
        assert -10 * math.log10(mse) > 30, (pitch, roll)
        swapped = tilt(upright, float(roll), float(pitch))[0].permute(1, 2, 0).numpy()  # a broken convention
        assert -10 * math.log10(((theirs - swapped)[band] ** 2).mean()) < 25


def test_official_lut_rejects_garbage():
    with pytest.raises(PanoramaError, match="x.mat: not a rotation LUT"):
        official_lut_angles(np.random.default_rng(0).normal(size=(16, 32, 3)), source="x.mat")


@pytest.fixture
def split_list(tmp_path):
    from scipy.io import savemat

    from upright.synthetic import render

    upright = torch.from_numpy(render(3, height=64, kind="indoor")).permute(2, 0, 1)[None].float() / 255
    rows = []
    for k, (pitch, roll) in enumerate([(12, -30), (-80, 45)]):
        up_dir, tilt_dir = tmp_path / "SUN" / "indoor_Up512", tmp_path / "SUN" / "indoor_R512"
        up_dir.mkdir(parents=True, exist_ok=True)
        tilt_dir.mkdir(parents=True, exist_ok=True)
        write_rgb(up_dir / f"pano{k}.jpg", to_uint8(upright))
        theirs = official_tilt(upright[0].permute(1, 2, 0).numpy().astype(np.float64), pitch, roll)
        write_rgb(tilt_dir / f"pano{k}.jpg", (theirs * 255 + 0.5).astype(np.uint8))
        savemat(tmp_path / f"LUT_P{pitch}_R{roll}_Y0.mat", {"LUT": official_lut(pitch, roll, 64, 128)})
        rows.append(f"H:\\data\\SUN\\indoor_R512\\pano{k}.jpg H:\\data\\LUT_P{pitch}_R{roll}_Y0.mat {pitch} {roll}")
    path = tmp_path / "test_label.txt"
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("mode", ["regenerate", "precomputed"])
def test_split_list_modes(split_list, mode):
    dataset = SplitListPanoramas(
        split_list, height=64, mode=mode, path_map={"H:\\data\\": str(split_list.parent) + "/"}
    )
    assert len(dataset) == 2
    item = dataset[1]
    assert item["angles"].tolist() == [-80.0, 45.0]
    assert item["source"].endswith("indoor_Up512/pano1.jpg")
    if mode == "precomputed":
        torch.testing.assert_close(item["lut"], upright_lut(-80.0, 45.0, 64, 128)[0], atol=2e-3, rtol=0)
        upright = item["upright"][None].float() / 255
        error = (item["erp"].float() / 255 - tilt(upright, -80.0, 45.0)[0]).abs()[:, 4:-4].mean()
        wrong = (item["erp"].float() / 255 - tilt(upright, 45.0, -80.0)[0]).abs()[:, 4:-4].mean()
        assert error < 0.05 and error < 0.5 * wrong


def test_split_list_errors_name_file_and_line(tmp_path):
    bad = tmp_path / "list.txt"
    bad.write_text("a_R512/x.jpg l.mat 1 2\na_R512/y.jpg l.mat 1.5 2\n")
    with pytest.raises(ValueError, match=r"list.txt:2: pitch and roll must be integers"):
        SplitListPanoramas(bad)
    bad.write_text("a_R512/x.jpg l.mat 1\n")
    with pytest.raises(ValueError, match=r"list.txt:1: expected"):
        SplitListPanoramas(bad)


# --- batch transform ---------------------------------------------------------------------------------


def make_batch(n: int = 3, h: int = 32) -> dict:
    upright = (smooth_panorama(h, 2 * h).expand(n, 3, h, 2 * h) * 255).round().to(torch.uint8)
    angles = torch.tensor([[10.0, -20.0], [-70.0, 5.0], [45.0, 80.0]])[:n]
    return {"upright": upright, "angles": angles, "index": torch.arange(n), "source": ["a"] * n}


# Independent references, in numpy: the conventions written out, and an analytic scene whose tilted image
# is known in closed form (channel c at direction d: 0.5 + 0.4·(a_c·d)).
SCENE = np.array([[0.8, -0.4, 0.45], [-0.3, 0.9, 0.3], [0.5, 0.5, -0.7]])


def numpy_rotation(p: float, r: float) -> np.ndarray:
    p, r = np.radians(p), np.radians(r)
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    return ry @ rx


def numpy_directions(h: int, w: int) -> np.ndarray:
    lat = np.pi / 2 - (np.arange(h) + 0.5) / h * np.pi
    lon = (np.arange(w) + 0.5) / w * 2 * np.pi - np.pi
    lat, lon = np.meshgrid(lat, lon, indexing="ij")
    return np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], -1)


def scene(d: np.ndarray) -> np.ndarray:
    return 0.5 + 0.4 * np.moveaxis(d @ SCENE.T, -1, 0)  # 3×...


def test_batch_transform_against_closed_form_references():
    h, w = 32, 64
    d = numpy_directions(h, w)
    angles = np.array([[10.0, -20.0], [-70.0, 5.0], [45.0, 80.0]])
    upright = torch.tensor(np.stack([scene(d)] * 3), dtype=torch.float32)
    batch = {"upright": upright, "angles": torch.tensor(angles, dtype=torch.float32), "source": ["a"] * 3}
    out = BatchTransform()(batch)
    assert out["erp"].shape == (3, 3, h, w) and out["cube"].shape == (3, 6, 3, h // 2, h // 2)
    assert out["lut"].shape == (3, 3, h, w) and out["angles"].shape == (3, 2) and out["source"] == ["a"] * 3
    torch.testing.assert_close(out["upright"], upright)
    for k, (p, r) in enumerate(angles):
        rot = numpy_rotation(p, r)
        # tilted(d′) = upright(Rᵀ·d′); the scene is linear in d, so bilinear sampling errs only by its curvature
        np.testing.assert_allclose(out["erp"][k].numpy(), scene(d @ rot), atol=0.02)
        np.testing.assert_allclose(out["lut"][k].numpy(), (d @ rot.T).transpose(2, 0, 1), atol=1e-5)  # R·d
        # cube faces F (+x) and U (+z): their centre pixels look along those axes of the tilted camera
        c = h // 4  # the four centre pixels of an h/2-wide face
        centres = out["cube"][k, :, :, c - 1 : c + 1, c - 1 : c + 1].mean((-1, -2)).numpy()  # 6×3
        np.testing.assert_allclose(centres[0], scene(np.array([1.0, 0, 0]) @ rot), atol=0.03)
        np.testing.assert_allclose(centres[4], scene(np.array([0, 0, 1.0]) @ rot), atol=0.03)


def test_training_augmentation_changes_upright_not_labels():
    torch.manual_seed(0)
    batch = make_batch()
    out = BatchTransform(augmentation=Augmentation(yaw=True, flip=1.0))(batch, train=True)
    assert not torch.allclose(out["upright"], batch["upright"].float() / 255)
    torch.testing.assert_close(out["angles"], batch["angles"])
    # The tilted input is the augmented upright image tilted by the unchanged label.
    torch.testing.assert_close(out["erp"], tilt(out["upright"], out["angles"][:, 0], out["angles"][:, 1]))
    assert BatchTransform(augmentation=Augmentation(yaw=False, flip=0, brightness=0, contrast=0, saturation=0))(
        batch, train=True
    )["upright"].equal(batch["upright"].float() / 255)


def test_corruptions_are_reproducible_per_sample():
    transform = BatchTransform(corruption=Corruption(noise_std=0.05, mosaic_size=12, mosaic_block=4, seed=3))
    full = transform(make_batch())
    single = transform({k: v[1:2] if not isinstance(v, list) else v[1:2] for k, v in make_batch().items()})
    torch.testing.assert_close(full["erp"][1:2], single["erp"])
    clean = BatchTransform()(make_batch())["erp"]
    assert 0.02 < float((full["erp"] - clean).std()) < 0.08


def test_mosaic_occludes_one_square_with_constant_blocks():
    image = torch.rand(2, 3, 40, 80)
    out = mosaic_occlusion(image, size=20, block=5, generator=torch.Generator().manual_seed(0))
    changed = (out != image).any(1)  # B×H×W
    for k in range(2):
        rows, cols = torch.nonzero(changed[k], as_tuple=True)
        assert rows.max() - rows.min() < 20 and cols.max() - cols.min() < 20
        assert changed[k].sum() > 0.8 * 400
        y, x = int(rows.min()), int(cols.min())
        cells = out[k, 0, y : y + 20, x : x + 20].unfold(0, 5, 5).unfold(1, 5, 5)  # 4×4 cells of 5×5
        assert torch.all(cells.amax((-1, -2)) == cells.amin((-1, -2)))
        torch.testing.assert_close(
            cells.mean((-1, -2)),
            image[k, 0, y : y + 20, x : x + 20].unfold(0, 5, 5).unfold(1, 5, 5).mean((-1, -2)),
        )
    assert gaussian_noise(image, 0.0) is image


def test_datamodule_end_to_end(folder, tmp_path):
    factory = functools.partial(FolderPanoramas, folder)
    data = PanoramaDataModule(
        train=factory,
        val=factory,
        test=factory,
        height=16,
        batch_size=4,
        manifest_dir=str(tmp_path / "run"),
        eval_tilt={"max_pitch": 30, "max_roll": 30},
    )
    data.setup("fit")
    data.setup("test")
    val_rows = read_manifest(tmp_path / "run" / "tilts_val.csv")
    assert len(val_rows) == 8 and max(abs(p) for _, _, p, _ in val_rows) <= 30
    assert read_manifest(tmp_path / "run" / "tilts_test.csv") != val_rows
    batch = next(iter(data.train_dataloader()))
    out = data.on_after_batch_transfer(batch, 0)
    assert out["erp"].shape == (4, 3, 16, 32) and out["cube"].shape == (4, 6, 3, 8, 8)
    first = next(iter(data.val_dataloader()))["angles"]
    assert torch.equal(first, next(iter(data.val_dataloader()))["angles"])
    with pytest.raises(ValueError, match="even"):
        PanoramaDataModule(height=15)


def test_photometric_jitter_equals_the_sequential_definition():
    from upright.data.corruptions import photometric_jitter

    images = torch.rand(3, 3, 8, 16)
    out = photometric_jitter(images, 0.3, 0.4, 0.5, generator=torch.Generator().manual_seed(5))
    g = torch.Generator().manual_seed(5)
    b, c, s = (1 + a * (2 * torch.rand(3, 1, 1, 1, generator=g) - 1) for a in (0.3, 0.4, 0.5))
    x = images * b  # brightness
    x = (x - x.mean(dim=(1, 2, 3), keepdim=True)) * c + x.mean(dim=(1, 2, 3), keepdim=True)  # contrast
    gray = (0.299 * x[:, :1] + 0.587 * x[:, 1:2] + 0.114 * x[:, 2:3]).expand_as(x)
    expected = ((x - gray) * s + gray).clamp(0, 1)  # saturation
    torch.testing.assert_close(out, expected)
    copy = images.clone()
    inplace = photometric_jitter(copy, 0.3, 0.4, 0.5, generator=torch.Generator().manual_seed(5), inplace=True)
    assert inplace.data_ptr() == copy.data_ptr()
    torch.testing.assert_close(inplace, expected)


def test_yaw_and_flip_are_column_permutations():
    from upright.data.corruptions import yaw_and_flip

    images = torch.randint(0, 255, (4, 3, 4, 16), dtype=torch.uint8)
    out = yaw_and_flip(images, yaw=True, flip=0.5, generator=torch.Generator().manual_seed(1))
    g = torch.Generator().manual_seed(1)
    shifts, flips = torch.randint(0, 16, (4,), generator=g), torch.rand(4, generator=g) < 0.5
    for k in range(4):
        expected = torch.roll(images[k], int(shifts[k]), dims=-1)
        torch.testing.assert_close(out[k], expected.flip(-1) if flips[k] else expected)
    assert flips.any() and not flips.all()  # the seed exercises both branches


def test_upright_splice_moves_whole_meridian_spans_or_polar_caps_in_place():
    from upright.data.corruptions import upright_splice

    images = torch.randint(0, 255, (12, 3, 36, 72), dtype=torch.uint8)
    assert upright_splice(images, 0.0) is images
    out = upright_splice(images, 1.0, (0.25, 0.5), (10.0, 50.0), torch.Generator().manual_seed(3))
    latitude = 90.0 - (np.arange(36) + 0.5) * 180.0 / 36  # row centres, numpy reference of the convention
    kinds = set()
    for k in range(12):
        changed = out[k] != images[k]
        columns, rows = changed.flatten(0, 1).any(0).numpy(), changed.transpose(0, 1).flatten(1).any(1).numpy()
        if rows.all():  # a span of whole columns: one circular run of 25–50 % of the 72 columns
            kinds.add("meridians")
            assert 18 <= int(columns.sum()) <= 36
            assert int(np.count_nonzero(np.diff(np.r_[columns, columns[0]].astype(int)))) == 2
            region = (slice(None), slice(None), torch.from_numpy(columns))
        else:  # a polar cap of whole rows beyond ±10–50° latitude
            assert columns.all()
            top = bool(rows[0])
            kinds.add("top" if top else "bottom")
            bound = np.abs(latitude[rows]).min()
            assert 10.0 <= bound <= 52.5 and (rows == (latitude >= bound if top else latitude <= -bound)).all()
            region = (slice(None), torch.from_numpy(rows), slice(None))
        donors = [j for j in range(12) if j != k and out[k][region].equal(images[j][region])]
        assert len(donors) == 1
    assert kinds == {"meridians", "top", "bottom"}  # the seed exercises every kind
    # label-free: the tilted input is the spliced upright image tilted by the unchanged label
    batch = make_batch()
    batch["upright"] = torch.stack([torch.roll(image, 9 * k, dims=-1) for k, image in enumerate(batch["upright"])])
    still = Augmentation(yaw=False, flip=0, brightness=0, contrast=0, saturation=0)
    spliced = BatchTransform(augmentation=replace(still, splice=1.0))(batch, train=True)
    torch.testing.assert_close(spliced["angles"], batch["angles"])
    assert not spliced["upright"].equal(BatchTransform(augmentation=still)(batch, train=True)["upright"])
    torch.testing.assert_close(
        spliced["erp"], tilt(spliced["upright"], spliced["angles"][:, 0], spliced["angles"][:, 1])
    )


def test_a_pattern_names_every_trainable_folder_and_each_keeps_its_folds(tmp_path):
    from PIL import Image

    from upright.benchmarks.real import _split_files
    from upright.data.io import expand_roots

    for folder, count in (("sets_train", 4), ("sets_train2", 5), ("other", 2)):
        (tmp_path / folder).mkdir()
        for k in range(count):
            Image.fromarray(np.full((8, 16, 3), 20 * k, np.uint8)).save(tmp_path / folder / f"{folder}_{k}.png")
    pattern = str(tmp_path / "sets_train*")
    assert expand_roots(pattern) == [tmp_path / "sets_train", tmp_path / "sets_train2"]
    assert expand_roots(f"{tmp_path / 'other'}, {pattern}")[0] == tmp_path / "other"
    with pytest.raises(FileNotFoundError, match="no folder matches"):
        expand_roots(str(tmp_path / "nothing*"))
    assert len(FolderPanoramas(pattern, height=8).files) == 9
    for fold in range(3):
        train = set(FolderPanoramas(pattern, height=8, cv_folds=3, cv_fold=fold).files)
        scored = {f for root in expand_roots(pattern) for f in _split_files(root, f"fold:{fold}/3")}
        assert not train & scored and len(train | scored) == 9  # the benchmark scores what training left out
    with pytest.raises(ValueError, match="one folder"):
        FolderPanoramas(pattern, height=8, split_file=tmp_path / "SPLITS.md", split="dev")
