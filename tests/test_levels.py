"""Levelling nominally upright training panoramas (upright.data.levels, FolderPanoramas(levels=…), upright level)."""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from upright.cli.main import main
from upright.data import FolderPanoramas
from upright.data.levels import FORMAT, estimate_level, level_key, levelled, read_levels
from upright.geometry import tilt, up_vector
from upright.synthetic import render

RESIDUAL = (2.5, -1.5)  # the camera's own idea of level is off by this (pitch, roll), degrees


@functools.lru_cache(maxsize=2)
def _scene(height: int = 256) -> np.ndarray:
    return render(4, height=height, kind="indoor")


def _tilted(image: np.ndarray, pitch: float, roll: float) -> np.ndarray:
    tensor = torch.from_numpy(image).permute(2, 0, 1)[None].float()
    return tilt(tensor, pitch, roll)[0].permute(1, 2, 0).round().clamp(0, 255).to(torch.uint8).numpy()


def _angle(a: tuple[float, float], b: tuple[float, float]) -> float:
    u, v = up_vector(*a).double(), up_vector(*b).double()
    return math.degrees(math.acos(float((u @ v).clamp(-1, 1))))


def _write(folder: Path, name: str, image: np.ndarray) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


def test_estimate_level_reads_a_known_residual() -> None:
    off = _tilted(_scene(), *RESIDUAL)
    level = estimate_level(off)
    assert level is not None
    assert _angle((level.pitch, level.roll), RESIDUAL) < 0.5
    assert level.spread_deg < 1.0
    assert estimate_level(_scene()) is not None
    assert _angle(tuple(estimate_level(_scene()).__dict__[k] for k in ("pitch", "roll")), (0.0, 0.0)) < 0.5


def test_estimate_level_declines_a_blank_image() -> None:
    assert estimate_level(np.full((128, 256, 3), 90, np.uint8)) is None


def test_levelled_undoes_the_residual() -> None:
    scene = _scene()
    off = _tilted(scene, *RESIDUAL)
    fixed = levelled(off, *RESIDUAL, 128).astype(np.float64)
    target = cv2.resize(scene, (256, 128), interpolation=cv2.INTER_AREA).astype(np.float64)
    raw = cv2.resize(off, (256, 128), interpolation=cv2.INTER_AREA).astype(np.float64)
    band = slice(16, 112)  # the poles lose most to resampling
    assert np.abs(fixed - target)[band].mean() < 0.5 * np.abs(raw - target)[band].mean()


def _levels_file(path: Path, levels: dict) -> Path:
    path.write_text(json.dumps({"format": FORMAT, "levels": levels, "declined": []}))
    return path


def test_folder_panoramas_levels_the_files_it_names(tmp_path: Path) -> None:
    folder = tmp_path / "set"
    off = _write(folder, "off", _tilted(_scene(), *RESIDUAL))
    _write(folder, "plain", _scene())
    levels = _levels_file(
        tmp_path / "levels.json", {level_key(off, folder): {"pitch": RESIDUAL[0], "roll": RESIDUAL[1]}}
    )
    data = FolderPanoramas(folder, height=128, levels=levels)
    assert data.levels == {off: RESIDUAL}
    plain_index = data.files.index(folder / "plain.png")
    off_index = data.files.index(off)
    expected = levelled(cv2.cvtColor(cv2.imread(str(off)), cv2.COLOR_BGR2RGB), *RESIDUAL, 128)
    assert np.array_equal(data.load(off_index)[0], expected)
    assert np.array_equal(data.load(plain_index)[0], FolderPanoramas(folder, height=128).load(plain_index)[0])


def test_level_key_names_folder_and_relative_path(tmp_path: Path) -> None:
    assert level_key(tmp_path / "set" / "a" / "b.jpg", tmp_path / "set") == "set/a/b"


@pytest.mark.parametrize(
    ("content", "problem"),
    [
        ("not json", "not a levels file"),
        (json.dumps({"format": "other", "levels": {}}), "not a levels file"),
        (json.dumps({"format": FORMAT, "levels": {"set/a": {"pitch": 1.0}}}), "'set/a' needs numeric"),
        (json.dumps({"format": FORMAT, "levels": {"set/a": {"pitch": 1.0, "roll": 95.0}}}), "outside ±90°"),
    ],
)
def test_read_levels_names_the_file_and_the_problem(tmp_path: Path, content: str, problem: str) -> None:
    path = tmp_path / "levels.json"
    path.write_text(content)
    with pytest.raises(ValueError, match=problem) as error:
        read_levels(path)
    assert str(path) in str(error.value)
    with pytest.raises(FileNotFoundError, match="upright level"):
        read_levels(tmp_path / "missing.json")


def test_level_command_writes_and_never_overwrites(tmp_path: Path) -> None:
    folder = tmp_path / "set"
    _write(folder, "off", _tilted(_scene(), *RESIDUAL))
    _write(folder, "blank", np.full((128, 256, 3), 90, np.uint8))
    (folder / "broken.jpg").write_bytes(b"not a jpeg")
    out = tmp_path / "levels.json"
    assert main(["level", str(folder), "--out", str(out), "--quiet"]) == 0
    document = json.loads(out.read_text())
    assert document["declined"] == ["set/blank"]
    assert list(document["unreadable"]) == ["set/broken"] and "broken.jpg" in document["unreadable"]["set/broken"]
    assert _angle(read_levels(out)["set/off"], RESIDUAL) < 0.5
    before = out.read_text()
    assert main(["level", str(folder), "--out", str(out), "--quiet"]) == 2
    assert out.read_text() == before
    assert main(["level", str(folder), "--out", str(out), "--quiet", "--overwrite"]) == 0
    assert main(["level", str(tmp_path / "nothing"), "--out", str(tmp_path / "x.json"), "--quiet"]) == 2
