"""``upright export``: ONNX and TorchScript graphs of a trained checkpoint, parity with the eager model."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from test_predict import trained_checkpoint

from upright.api import load_checkpoint
from upright.cli.main import main
from upright.export import AnglePath, FullModel, example_inputs, export, run_exported

ANGLE_TOL_DEG = 1e-3


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return trained_checkpoint(tmp_path_factory)


def _parity(ckpt: Path, fmt: str, out: Path) -> None:
    if fmt == "onnx":
        pytest.importorskip("onnx")
        pytest.importorskip("onnxruntime")
    result = export(ckpt, fmt, out)
    net, _ = load_checkpoint(ckpt)
    erp, cube = example_inputs(net.img_height, batch=3, seed=7)  # a batch size the export never saw
    with torch.no_grad():
        eager = net(erp, cube)
    angle_path = Path(result["graphs"]["angle"]["path"])
    full_path = Path(result["graphs"]["full"]["path"])
    assert angle_path.is_file() and full_path.is_file()
    (angles,) = run_exported(angle_path, (erp, cube))
    assert angles.shape == (3, 2)
    assert (angles - eager["angles"]).abs().max().item() <= ANGLE_TOL_DEG
    full_angles, lut = run_exported(full_path, (erp, cube))
    assert (full_angles - eager["angles"]).abs().max().item() <= ANGLE_TOL_DEG
    assert lut.shape == eager["lut"].shape and (lut - eager["lut"]).abs().max().item() <= 1e-4
    assert result["graphs"]["angle"]["parity"]["angles"] <= ANGLE_TOL_DEG


@pytest.mark.slow
def test_onnx_export_parity(ckpt, tmp_path) -> None:
    _parity(ckpt, "onnx", tmp_path)
    import onnx

    model = onnx.load(str(tmp_path / "last.angle.onnx"))
    onnx.checker.check_model(model)
    assert [i.name for i in model.graph.input] == ["erp"]  # the angle head reads only the ConvNeXt branch
    assert [o.name for o in model.graph.output] == ["angles"]
    full = onnx.load(str(tmp_path / "last.full.onnx"))
    assert [i.name for i in full.graph.input] == ["erp", "cube"]
    assert [o.name for o in full.graph.output] == ["angles", "lut"]


@pytest.mark.slow
def test_torchscript_export_parity(ckpt, tmp_path) -> None:
    _parity(ckpt, "torchscript", tmp_path)


@pytest.mark.slow
def test_export_command(ckpt, tmp_path, capsys) -> None:
    fmt = "onnx" if _has("onnxruntime") else "torchscript"
    assert main(["export", "--ckpt", str(ckpt), "--format", fmt, "--out", str(tmp_path), "--what", "angle"]) == 0
    printed = capsys.readouterr().out
    assert "angle:" in printed and "max |Δ| angles" in printed
    assert main(["export", "--ckpt", str(tmp_path / "missing.ckpt"), "--format", fmt]) == 2


@pytest.mark.slow
def test_angle_path_is_the_network_angle_output() -> None:
    from upright.models import build_network

    torch.manual_seed(0)
    net = build_network("tiny", variant="full").eval()
    erp, cube = example_inputs(64, 2)
    with torch.no_grad():
        out = net(erp, cube)
        torch.testing.assert_close(AnglePath(net)(erp, cube), out["angles"])
        angles, lut = FullModel(net)(erp, cube)
    torch.testing.assert_close(lut, out["lut"])
    with pytest.raises(ValueError, match="no angle head"):
        AnglePath(build_network("tiny", variant="lut_only"))


def _has(module: str) -> bool:
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def test_explicit_alignment_exports_to_onnx(tmp_path) -> None:
    """The explicit-alignment ViT (inverse patchify + cube_to_erp) traces for ONNX too."""
    pytest.importorskip("onnx")
    ort = pytest.importorskip("onnxruntime")
    from upright.models import build_network

    net = build_network("tiny", variant="full", alignment="exp").eval()
    erp, cube = example_inputs(net.img_height, batch=1, seed=3)
    path = tmp_path / "exp.onnx"
    torch.onnx.export(net, (erp, cube), str(path), dynamo=False, opset_version=17, input_names=["erp", "cube"])
    session = ort.InferenceSession(str(path))
    feeds = {i.name: (erp if i.name == "erp" else cube).numpy() for i in session.get_inputs()}
    angles = torch.from_numpy(session.run(None, feeds)[0])
    with torch.no_grad():
        assert (angles - net(erp, cube)["angles"]).abs().max().item() <= ANGLE_TOL_DEG
