"""Using a trained model: ``upright predict`` (files, folders, globs, bad input), the Corrector API, checkpoints."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from upright.api import Corrector, DeclinedError, Prediction, correct_uint8, load_checkpoint, network_input
from upright.cli.main import main
from upright.data.io import PanoramaError
from upright.geometry import correct, erp_to_cube, rotation_matrix, tilt, up_vector
from upright.metrics.functional import up_vector_error
from upright.synthetic import render

ROOT = Path(__file__).resolve().parents[1]


# -- fixtures ------------------------------------------------------------------------------------------------------
def trained_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``checkpoints/last.ckpt`` of a real tiny training run (64×128), trained once per test session."""
    run_dir = tmp_path_factory.getbasetemp() / "predict_run"
    ckpt = run_dir / "checkpoints" / "last.ckpt"
    if ckpt.is_file():
        return ckpt
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import open_dict

    from upright.cli.train import run
    from upright.config import register_configs

    register_configs()
    os.environ.setdefault("PROJECT_ROOT", str(ROOT))
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=["debug=limit", "task=joint", "branches=full", "logger=csv"])
    with open_dict(cfg):
        cfg.paths.output_dir = str(run_dir)
        cfg.print_metrics = False
    run(cfg)
    assert ckpt.is_file()
    return ckpt


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return trained_checkpoint(tmp_path_factory)


def _upright(index: int = 4, height: int = 128, kind: str = "indoor") -> torch.Tensor:
    return torch.from_numpy(render(index, height=height, kind=kind)).permute(2, 0, 1)[None].float() / 255.0


def _to_uint8(image: torch.Tensor) -> np.ndarray:
    return (image[0].clamp(0, 1).permute(1, 2, 0).numpy() * 255 + 0.5).astype(np.uint8)


def _write(path: Path, rgb: np.ndarray, params: list[int] | None = None) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR) if rgb.ndim == 3 and rgb.shape[2] == 3 else rgb
    assert cv2.imwrite(str(path), bgr, params or [])
    return path


def _records(out: Path) -> dict[str, dict]:
    lines = (out / "predictions.jsonl").read_text().splitlines()
    return {Path(r["file"]).name: r for r in map(json.loads, lines)}


def _psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return 10 * np.log10(255.0**2 / max(mse, 1e-12))


class OracleNet(torch.nn.Module):
    """A stand-in network that answers known angles: isolates the correction chain from model accuracy."""

    def __init__(self, angles: list[tuple[float, float]], img_height: int = 64) -> None:
        super().__init__()
        self.img_height = img_height
        self.register_buffer("answers", torch.tensor(angles))

    def forward(self, erp: torch.Tensor, cube: torch.Tensor) -> dict[str, torch.Tensor]:
        assert erp.shape[1:] == (3, self.img_height, 2 * self.img_height)
        assert cube.shape[1:] == (6, 3, self.img_height // 2, self.img_height // 2)
        return {"angles": self.answers[torch.arange(erp.shape[0]) % len(self.answers)]}  # copies stack copy-major


# -- the correction chain ------------------------------------------------------------------------------------------
def test_uint8_correction_matches_geometry_correct_in_bands() -> None:
    image = _to_uint8(tilt(_upright(2, 64), 20.0, -35.0))
    reference = _to_uint8(correct(torch.from_numpy(image).permute(2, 0, 1)[None].float() / 255.0, 20.0, -35.0))
    banded = correct_uint8(image, 20.0, -35.0, band_pixels=128 * 7)  # 7 rows per band, last band partial
    assert banded.shape == image.shape and banded.dtype == np.uint8
    assert np.abs(banded.astype(int) - reference.astype(int)).max() <= 1


def test_correction_keeps_the_pixel_format_of_any_array() -> None:
    """16-bit, float (HDR, unclipped), gray and RGBA arrays are corrected in their own format, by the same maths."""
    from upright.geometry import correct_array

    float_image = tilt(_upright(1, 64), 20.0, -35.0)  # 1×3×64×128 in [0, 1]
    reference = correct(float_image, 20.0, -35.0)[0].permute(1, 2, 0).numpy()  # 64×128×3 float
    rgb = float_image[0].permute(1, 2, 0).numpy()
    deep = (rgb * 65535 + 0.5).astype(np.uint16)
    out = correct_array(deep, 20.0, -35.0, band_pixels=128 * 5)
    assert out.dtype == np.uint16 and out.shape == deep.shape
    assert np.abs(out / 65535.0 - reference).max() < 2e-4  # 16-bit precision, not 8-bit (1/255 = 4e-3)
    assert (out % 257 != 0).mean() > 0.9  # the low byte carries information
    hdr = correct_array(rgb * 40.0, 20.0, -35.0)  # radiance above 1 is not clipped
    assert hdr.dtype == np.float32 and np.allclose(hdr, reference * 40.0, atol=1e-4)
    gray = correct_array(deep[..., 1], 20.0, -35.0)
    assert gray.shape == deep.shape[:2] and np.array_equal(gray, out[..., 1])
    rgba = np.concatenate([deep, deep[..., :1]], axis=2)
    corrected = correct_array(rgba, 20.0, -35.0)
    assert corrected.shape == rgba.shape and np.array_equal(corrected[..., :3], out)
    assert np.array_equal(corrected[..., 3], out[..., 0])  # alpha is resampled like any channel
    with pytest.raises(ValueError, match="pixel type"):
        correct_array(deep.astype(np.int32), 1.0, 2.0)


def test_known_angles_give_back_the_upright_image_at_full_resolution() -> None:
    upright = _upright(4, 256)
    angles = [(25.0, -15.0), (-40.0, 30.0)]
    tilted = [_to_uint8(tilt(upright, p, r)) for p, r in angles]
    corrector = Corrector(OracleNet(angles), method="network", ensemble=1, refine_steps=0)
    results = corrector.predict_batch(tilted)
    truth = _to_uint8(upright)
    for result, (p, r) in zip(results, angles, strict=True):
        assert (result.pitch, result.roll) == pytest.approx((p, r))
        assert result.image.shape == (256, 512, 3)  # the input's resolution, not the network's 64×128
        assert _psnr(result.image, truth) > 35  # two bilinear resamplings of the same scene (≈ 41 dB)
        assert _psnr(tilted[angles.index((p, r))], truth) < 20  # the tilt was really undone


def test_predict_vp_recovers_known_tilts(tmp_path: Path) -> None:
    tilts = {"a.png": (15.0, -10.0), "b.jpg": (-30.0, 25.0)}
    for name, (p, r) in tilts.items():
        _write(tmp_path / "in" / name, _to_uint8(tilt(_upright(4, 256), p, r)), [cv2.IMWRITE_JPEG_QUALITY, 98])
    out = tmp_path / "out"
    assert main(["predict", str(tmp_path / "in"), "--out", str(out), "--method", "vp", "--quiet"]) == 0
    records = _records(out)
    for name, (p, r) in tilts.items():
        record = records[name]
        error = up_vector_error(torch.tensor([[record["pitch"], record["roll"]]]), torch.tensor([[p, r]])).item()
        assert error < 1.5, (name, record)
        np.testing.assert_allclose(record["rotation"], rotation_matrix(record["pitch"], record["roll"]), atol=1e-6)
        np.testing.assert_allclose(record["up"], up_vector(record["pitch"], record["roll"]), atol=1e-6)
        written = cv2.imread(record["output"])
        assert written.shape == (256, 512, 3)
        assert Path(record["output"]).name == f"{Path(name).stem}_upright{Path(name).suffix}"


# -- the network path ----------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_predict_with_checkpoint_runs_the_network_at_its_size_and_corrects_at_full_size(ckpt, tmp_path) -> None:
    image = _to_uint8(tilt(_upright(1, 160), 30.0, 20.0))  # 160×320: not the network's 64×128
    path = _write(tmp_path / "in" / "pano.jpg", image, [cv2.IMWRITE_JPEG_QUALITY, 95])
    out = tmp_path / "out"
    code = main(["predict", str(path), "--out", str(out), "--ckpt", str(ckpt), "--method", "network",
                 "--ensemble", "1", "--refine-steps", "0", "--device", "cpu", "--quiet"])  # fmt: skip
    assert code == 0
    record = _records(out)["pano.jpg"]
    assert set(record) >= {"file", "pitch", "roll", "rotation", "up", "seconds", "confidence", "source"}
    # The same numbers by hand: area-resize the original, cubemap, network.
    net, hparams = load_checkpoint(ckpt)
    assert hparams["preset"] == "tiny" and net.img_height == 64
    decoded = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    small = cv2.resize(decoded, (128, 64), interpolation=cv2.INTER_AREA)
    np.testing.assert_array_equal(network_input(decoded, 64), small)
    erp = torch.from_numpy(small).permute(2, 0, 1)[None].float() / 255.0
    with torch.no_grad():
        angles = net(erp, erp_to_cube(erp, 32))["angles"][0]
    assert (record["pitch"], record["roll"]) == pytest.approx(angles.tolist(), abs=1e-4)
    written = cv2.cvtColor(cv2.imread(record["output"]), cv2.COLOR_BGR2RGB)
    assert written.shape == (160, 320, 3)
    expected = _to_uint8(correct(torch.from_numpy(decoded).permute(2, 0, 1)[None].float() / 255.0, *angles.tolist()))
    assert _psnr(written, expected) > 35  # JPEG quality 95 of the same correction


@pytest.mark.slow
def test_bad_inputs_are_reported_per_file_and_the_rest_is_processed(ckpt, tmp_path) -> None:
    good = _to_uint8(tilt(_upright(3, 64), 10.0, 5.0))
    folder = tmp_path / "in"
    _write(folder / "good.png", good)
    _write(folder / "gray.png", cv2.cvtColor(good, cv2.COLOR_RGB2GRAY))
    _write(folder / "rgba.png", cv2.cvtColor(good, cv2.COLOR_RGB2BGRA))
    _write(folder / "deep.png", good.astype(np.uint16) * 257)  # 16-bit
    _write(folder / "square.png", good[:, :64])
    _write(folder / "tiny.png", good[:4, :8])
    (folder / "empty.jpg").write_bytes(b"")
    (folder / "corrupt.jpg").write_bytes(b"\xff\xd8\xff\xe0 this is not a JPEG" * 10)
    pil = pytest.importorskip("PIL.Image")
    pil.fromarray(good).convert("CMYK").save(folder / "cmyk.jpg", quality=95)
    out = tmp_path / "out"
    missing = str(tmp_path / "missing.png")
    code = main(["predict", str(folder), missing, "--out", str(out), "--ckpt", str(ckpt), "--batch-size", "3",
                 "--quiet"])  # fmt: skip
    assert code == 1  # not every input succeeded
    records = _records(out)
    problems = {
        "square.png": "not a 2:1",
        "tiny.png": "too small",
        "empty.jpg": "empty file",
        "corrupt.jpg": "unreadable or corrupt",
        "missing.png": "no such file",
    }
    for name, problem in problems.items():
        assert problem in records[name]["error"] and name in records[name]["error"], records[name]
    formats = {  # each output in its input's pixel format, at the full input size
        "good.png": ((64, 128, 3), np.uint8),
        "gray.png": ((64, 128), np.uint8),
        "rgba.png": ((64, 128, 4), np.uint8),
        "deep.png": ((64, 128, 3), np.uint16),
        "cmyk.jpg": ((64, 128, 3), np.uint8),  # decoded to RGB
    }
    for name, (shape, dtype) in formats.items():
        record = records[name]
        assert "error" not in record, record
        written = cv2.imread(record["output"], cv2.IMREAD_UNCHANGED)
        assert written.shape == shape and written.dtype == dtype, name
    assert len(records) == 10
    # Only good files: exit code 0.
    again = main(["predict", str(folder / "good.png"), str(folder / "g*.png"), "--out", str(tmp_path / "o2"),
                  "--ckpt", str(ckpt), "--quiet"])  # fmt: skip
    assert again == 0 and len(_records(tmp_path / "o2")) == 2  # good.png once, gray.png from the glob


@pytest.mark.slow
def test_inputs_are_never_written_over(ckpt, tmp_path) -> None:
    folder = tmp_path / "in"
    _write(folder / "a.png", _to_uint8(_upright(0, 64)))
    _write(folder / "sub" / "a.png", _to_uint8(_upright(1, 64)))
    before = {p: p.read_bytes() for p in folder.rglob("*.png")}
    refused = main(["predict", str(folder), "--out", str(folder), "--ckpt", str(ckpt), "--quiet"])
    assert refused == 2 and not (folder / "predictions.jsonl").exists()
    out = folder / "results"  # inside the input folder: results are not picked up on a re-run
    for again in ([], ["--overwrite"]):  # a second run into the same --out needs --overwrite
        assert main(["predict", str(folder), "--out", str(out), "--ckpt", str(ckpt), "--quiet", *again]) == 0
        assert len((out / "predictions.jsonl").read_text().splitlines()) == 2
    assert (out / "a_upright.png").is_file() and (out / "sub" / "a_upright.png").is_file()
    assert {p: p.read_bytes() for p in before} == before


def test_vp_declines_featureless_input_as_a_per_file_error(tmp_path) -> None:
    _write(tmp_path / "flat.png", np.full((128, 256, 3), 128, np.uint8))
    _write(tmp_path / "room.png", _to_uint8(tilt(_upright(4, 256), 5.0, 5.0)))
    out = tmp_path / "out"
    inputs = [str(tmp_path / "flat.png"), str(tmp_path / "room.png")]
    code = main(["predict", *inputs, "--out", str(out), "--method", "vp", "--quiet"])
    assert code == 1
    records = _records(out)
    assert "declined: too little line evidence" in records["flat.png"]["error"]
    assert "error" not in records["room.png"]
    with pytest.raises(DeclinedError):
        Corrector.vp().predict(tmp_path / "flat.png")


def test_usage_errors_exit_2(tmp_path) -> None:
    assert main(["predict", str(tmp_path), "--out", str(tmp_path / "o"), "--method", "vp", "--ensemble", "4"]) == 2
    assert main(["predict", str(tmp_path), "--out", str(tmp_path / "o"), "--ckpt", str(tmp_path / "no.ckpt")]) == 2
    assert main(["predict", str(tmp_path), "--out", str(tmp_path / "o"), "--method", "vp", "--mode", "lut"]) == 2
    assert main(["predict", str(tmp_path), "--out", str(tmp_path / "o"), "--method", "vp", "--refiner", "self"]) == 2
    assert main(["predict", str(tmp_path), "--out", str(tmp_path / "o"), "--refiner", str(tmp_path / "no.pt")]) == 2


# -- the Python API ------------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_corrector_api_round_trip(ckpt, tmp_path) -> None:
    image = _to_uint8(tilt(_upright(2, 96), -20.0, 35.0))  # 96×192
    path = _write(tmp_path / "pano.png", image)
    corrector = Corrector.from_checkpoint(ckpt, device="cpu", ensemble=1, refine_steps=0)
    from_path = corrector.predict(path)
    from_array = corrector.predict(image)
    from_tensor = corrector.predict(torch.from_numpy(image).permute(2, 0, 1).float() / 255.0)
    assert isinstance(from_path, Prediction) and from_path.file == str(path)
    for other in (from_array, from_tensor):
        assert (other.pitch, other.roll) == pytest.approx((from_path.pitch, from_path.roll), abs=1e-5)
    np.testing.assert_allclose(from_path.rotation, rotation_matrix(from_path.pitch, from_path.roll), atol=1e-6)
    np.testing.assert_allclose(from_path.up, from_path.rotation[:, 2], atol=1e-12)
    assert from_path.image.shape == (96, 192, 3) and from_path.image.dtype == np.uint8
    assert from_path.seconds > 0
    lut = Corrector.from_checkpoint(ckpt, mode="lut", ensemble=1, refine_steps=0).predict(path)
    assert lut.image.shape == (64, 128, 3)  # the network's native resolution
    assert (lut.pitch, lut.roll) == pytest.approx((from_path.pitch, from_path.roll), abs=1e-5)
    with pytest.raises(PanoramaError, match="not a 2:1"):
        corrector.predict(image[:, :96])
    hybrid = Corrector.from_checkpoint(ckpt, method="hybrid", ensemble=1, refine_steps=0).predict(
        image, return_image=False
    )
    assert hybrid.method == "hybrid" and 0.0 <= hybrid.confidence <= 1.0 and hybrid.image is None
    assert hybrid.extra["source"] in ("manhattan", "horizon", "prior")
    prior = np.asarray(up_vector(from_path.pitch, from_path.roll), dtype=float)
    assert np.degrees(np.arccos(np.clip(prior @ hybrid.up, -1, 1))) <= 45.0 + 1e-6  # within the largest radius
    import upright

    assert upright.Corrector is Corrector


@pytest.mark.slow
def test_checkpoint_of_another_preset_or_variant_fails_naming_both(ckpt, tmp_path) -> None:
    with pytest.raises(ValueError, match=r"preset='tiny'.*preset='small'"):
        Corrector.from_checkpoint(ckpt, preset="small")
    with pytest.raises(ValueError, match=r"variant='full'.*variant='cnn_only'"):
        Corrector.from_checkpoint(ckpt, variant="cnn_only")
    checkpoint = torch.load(ckpt, weights_only=True)
    # Weights of another architecture under this checkpoint's hyper-parameters.
    checkpoint["hyper_parameters"]["network"]["encoder"] = "cnn"
    bad = tmp_path / "mismatch.ckpt"
    torch.save(checkpoint, bad)
    with pytest.raises(ValueError, match=r"mismatch\.ckpt.*do not fit.*unexpected"):
        load_checkpoint(bad)
    checkpoint["hyper_parameters"]["network"]["variant"] = "vit_only"  # contradicts encoder=cnn
    torch.save(checkpoint, bad)
    with pytest.raises(ValueError, match=r"mismatch\.ckpt.*inconsistent.*contradicts"):
        load_checkpoint(bad)
    state = torch.load(ckpt, weights_only=True)
    key = next(k for k, v in state["state_dict"].items() if k.startswith("net.") and v.ndim == 2)
    state["state_dict"][key] = torch.zeros(3, 3)
    torch.save(state, bad)
    with pytest.raises(ValueError, match=rf"shape mismatch 1: {key[4:]}"):
        load_checkpoint(bad)
    pickled = tmp_path / "pickled.ckpt"
    torch.save(
        {"state_dict": {}, "hyper_parameters": {"network": {"preset": "tiny"}}, "x": OracleNet([(0, 0)])}, pickled
    )
    with pytest.raises(ValueError, match="weights_only=True"):
        load_checkpoint(pickled)


def test_import_upright_stays_light() -> None:
    code = "import sys, upright; assert 'torch' not in sys.modules; print(sorted(dir(upright)))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert "Corrector" in result.stdout
