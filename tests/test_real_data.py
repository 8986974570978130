"""Training on real photographs: the mixed dataset, camera artefacts, the upright-stage corruption, data=real_mix."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import smooth_panorama

from upright.data import BatchTransform, Corruption, MixedPanoramas, SyntheticPanoramas, TiltSampler
from upright.data.artefacts import (
    CameraArtefacts,
    exposure_white_balance,
    gaussian_blur,
    jpeg,
    nadir_blob,
    sensor_noise,
    stitching_seam,
)
from upright.geometry import tilt


def _synthetic(length: int, seed: int):
    def factory(height: int, tilts: TiltSampler | None = None) -> SyntheticPanoramas:
        return SyntheticPanoramas(length=length, height=height, seed=seed, tilts=tilts, cache=False)

    return factory


def test_mixed_panoramas_walk_every_part_with_its_repeat_count() -> None:
    mixed = MixedPanoramas({"a": _synthetic(3, 0), "b": _synthetic(2, 1)}, height=16, repeats={"b": 4})
    assert len(mixed) == 3 + 2 * 4
    assert mixed.shares() == pytest.approx({"a": 3 / 11, "b": 8 / 11})
    sources = [mixed.source(i) for i in range(len(mixed))]
    assert sources[:3] == ["synthetic:0:0", "synthetic:0:1", "synthetic:0:2"]
    assert sources[3:] == ["synthetic:1:0", "synthetic:1:1"] * 4
    item = mixed[5]
    assert item["index"] == 5 and item["source"] == "synthetic:1:0" and item["upright"].shape == (3, 16, 32)
    with pytest.raises(IndexError):
        mixed[11]
    with pytest.raises(ValueError, match="unknown parts"):
        MixedPanoramas({"a": _synthetic(3, 0)}, height=16, repeats={"c": 1})
    with pytest.raises(ValueError, match="no part"):
        MixedPanoramas({"a": _synthetic(3, 0)}, height=16, repeats={"a": 0})


def _batch(n: int = 4, h: int = 32) -> torch.Tensor:
    return smooth_panorama(h, 2 * h).expand(n, 3, h, 2 * h).contiguous()


def test_artefacts_keep_shape_and_range_and_probability_zero_is_identity() -> None:
    images = _batch()
    generator = torch.Generator().manual_seed(0)
    out = CameraArtefacts(probability=1.0)(images, generator)
    assert out.shape == images.shape and out.min() >= 0 and out.max() <= 1
    assert not torch.allclose(out, images)
    assert torch.equal(CameraArtefacts(probability=0.0)(images), images)
    assert torch.equal(images, _batch())  # the input is never modified


def test_nadir_blob_covers_only_the_bottom_cap() -> None:
    images = _batch(2, 64)
    out = nadir_blob(images, max_radius_deg=20.0, generator=torch.Generator().manual_seed(1))
    changed = (out - images).abs().amax(dim=(0, 1, 3)) > 1e-3  # per row
    rows = torch.nonzero(changed).flatten()
    assert rows.numel() > 0 and rows.min() >= 64 * (1 - 27 / 180)  # within 20°·1.35 (wobble) of the nadir
    assert torch.allclose(out[..., :32, :], images[..., :32, :])


def test_seam_shifts_one_band_of_columns() -> None:
    images = torch.rand(1, 3, 32, 64)
    out = stitching_seam(images, max_shift=2, generator=torch.Generator().manual_seed(0))
    columns = torch.nonzero((out - images).abs().amax(dim=(0, 1, 2)) > 0).flatten()
    assert 0 < columns.numel() < 64 // 3 + 1


def test_each_artefact_changes_the_image_the_way_it_says() -> None:
    images = _batch(2, 32)
    generator = torch.Generator().manual_seed(2)
    blurred = gaussian_blur(images, torch.tensor([2.0, 0.0]))
    assert blurred[0].var() < images[0].var() and torch.equal(blurred[1], images[1])
    noisy = sensor_noise(images.clone(), 0.05, generator)
    assert 0 < float((noisy - images).std()) < 0.08
    compressed = jpeg(images, torch.tensor([20, 95]))
    assert float((compressed[0] - images[0]).abs().mean()) > float((compressed[1] - images[1]).abs().mean())
    exposed = exposure_white_balance(images.clone(), 1.0, 0.0, generator)
    ratio = exposed[:, 1] / images[:, 1].clamp_min(1e-3)
    assert torch.allclose(ratio[0][images[0, 1] < 0.4], ratio[0][images[0, 1] < 0.4].median(), atol=1e-2)


def test_artefacts_and_upright_corruption_apply_to_training_batches_only() -> None:
    upright = (_batch(3, 32) * 255).round().to(torch.uint8)
    batch = {"upright": upright, "angles": torch.tensor([[10.0, 5.0], [-20.0, 30.0], [0.0, 0.0]])}
    transform = BatchTransform(
        artefacts=CameraArtefacts(probability=1.0), corruption=Corruption(noise_std=0.05, stage="upright")
    )
    clean = tilt(upright.float() / 255, batch["angles"][:, 0], batch["angles"][:, 1])
    evaluation = transform(dict(batch), train=False)
    torch.testing.assert_close(evaluation["erp"], clean)  # never on validation/test inputs or ground truth
    torch.testing.assert_close(evaluation["upright"], upright.float() / 255)
    first, second = transform(dict(batch), train=True), transform(dict(batch), train=True)
    assert not torch.allclose(first["erp"], clean)
    assert not torch.allclose(first["upright"], second["upright"])  # freshly drawn every time


def test_real_mix_builds_every_trainable_real_set(shared_dir) -> None:
    from hydra.utils import instantiate
    from test_suite import compose_cfg

    root = Path(__file__).resolve().parents[1]
    cfg = compose_cfg("train", ["experiment=real_cpu", "data.train.parts.synthetic.length=4", f"paths.root_dir={root}"])
    data = instantiate(cfg.data, manifest_dir=None)
    train = data.build("train")
    counts = {name: len(d) for name, d, _ in train.parts}
    assert counts["real_train"] >= 60 and counts["real_train2"] >= 123
    assert train.shares()["synthetic"] < 0.01
    stems = {Path(train.source(i)).stem for i in range(len(train)) if not train.source(i).startswith("synthetic")}
    dev_and_holdout = {p.stem for p in (shared_dir / "data" / "real_panoramas").glob("*.jpg")}
    assert len(stems) >= 183 and not stems & dev_and_holdout  # never the evaluation set
    assert len(data.build("test")) == 22
    item = train[len(train) - 1]
    assert item["upright"].dtype == torch.uint8 and np.isfinite(item["angles"].numpy()).all()
