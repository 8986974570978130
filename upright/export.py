"""Export a checkpoint's angle path and full model to ONNX or TorchScript (what ``upright export`` runs).

    >>> from upright.export import export
    >>> export("outputs/.../checkpoints/last.ckpt", "onnx")        # → last.angle.onnx, last.full.onnx

Two graphs, both with inputs ``erp`` (B×3×H×2H float RGB in [0, 1], H = the checkpoint's ``img_height``) and
``cube`` (B×6×3×H/2×H/2, faces F R B L U D as :func:`upright.geometry.erp_to_cube`):

- ``<stem>.angle.<ext>``: the angle path (encoder + angle head) → ``angles`` (B×2 [pitch, roll], degrees).
  The angle head reads the ConvNeXt branch's deepest map, so in ONNX, whose exporter drops unused inputs, this
  graph has the single input ``erp`` (feed the inputs ``session.get_inputs()`` lists); TorchScript keeps both;
- ``<stem>.full.<ext>``: the full model → ``angles`` and ``lut`` (B×3×H×2H), the heads the variant has.

ONNX goes through the TorchScript-based exporter (``torch.onnx.export(..., dynamo=False)``, opset 17,
dynamic batch axis): torch 2.13 defaults to the dynamo exporter, which needs ``onnxscript``; the legacy one needs
no extra package. TorchScript uses ``torch.jit.trace``. After writing, each file is checked against the eager
model on random inputs (``--check``, default on: ONNX Runtime when installed, else skipped with a note) and the
maximum |Δangle| (degrees) and |Δlut| are printed.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn

from upright.geometry import erp_to_cube
from upright.models.checkpoint import describe_network, load_checkpoint

FORMATS = {"onnx": ".onnx", "torchscript": ".pt"}
OPSET = 17
ANGLE_TOLERANCE_DEG = 1e-3


class AnglePath(nn.Module):
    """The network's angle path only: encoder + angle head, ``(erp, cube) → angles`` (B×2, degrees)."""

    def __init__(self, net: nn.Module) -> None:
        super().__init__()
        if "angle" not in net.heads:
            raise ValueError("this network has no angle head (variant lut_only): export the full model instead")
        self.encoder, self.head = net.encoder, net.heads["angle"]

    def forward(self, erp: Tensor, cube: Tensor) -> Tensor:
        return self.head(self.encoder(erp, cube))["angles"]


class FullModel(nn.Module):
    """The whole network as a tuple of tensors, ``(erp, cube) → (angles, lut)`` (the heads it has)."""

    def __init__(self, net: nn.Module) -> None:
        super().__init__()
        self.net = net
        self.outputs = [name for name in ("angles", "lut") if name in _output_names(net)]

    def forward(self, erp: Tensor, cube: Tensor) -> tuple[Tensor, ...]:
        out = self.net(erp, cube)
        return tuple(out[name] for name in self.outputs)


def _output_names(net: nn.Module) -> list[str]:
    return (["angles"] if "angle" in net.heads else []) + (["lut"] if "lut" in net.heads else [])


def example_inputs(img_height: int, batch: int = 1, seed: int = 0) -> tuple[Tensor, Tensor]:
    """A smooth random panorama batch and its cubemap at the network's input size."""
    generator = torch.Generator().manual_seed(seed)
    h = img_height
    coarse = torch.rand(batch, 3, h // 8, h // 4, generator=generator)
    erp = torch.nn.functional.interpolate(coarse, (h, 2 * h), mode="bilinear", align_corners=False)
    return erp, erp_to_cube(erp, h // 2)


def graphs(net: nn.Module, what: str = "both") -> dict[str, tuple[nn.Module, list[str]]]:
    """``{"angle": (module, output names), "full": ...}`` of the requested graphs."""
    result: dict[str, tuple[nn.Module, list[str]]] = {}
    if what in ("angle", "both") and "angle" in net.heads:
        result["angle"] = (AnglePath(net).eval(), ["angles"])
    if what in ("full", "both"):
        full = FullModel(net).eval()
        result["full"] = (full, full.outputs)
    if not result:
        raise ValueError(f"nothing to export for --what {what} (the network has heads {list(net.heads)})")
    return result


def export_onnx(module: nn.Module, inputs: tuple[Tensor, Tensor], path: Path, outputs: list[str], opset: int) -> None:
    """Write ``module`` as ONNX with a dynamic batch axis (TorchScript-based exporter, no onnxscript needed)."""
    axes = {name: {0: "batch"} for name in ["erp", "cube", *outputs]}
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the legacy exporter's deprecation and tracer notes
        torch.onnx.export(
            module,
            inputs,
            str(path),
            input_names=["erp", "cube"],
            output_names=outputs,
            dynamic_axes=axes,
            opset_version=opset,
            dynamo=False,
            do_constant_folding=True,
        )


def export_torchscript(module: nn.Module, inputs: tuple[Tensor, Tensor], path: Path) -> None:
    """Write ``module`` traced with ``torch.jit.trace`` (``torch.jit.load`` reads it back)."""
    with warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(module, inputs, check_trace=False)
    traced.save(str(path))


def has_onnxruntime() -> bool:
    try:
        import onnxruntime  # noqa: F401
    except ImportError:
        return False
    return True


def onnx_feeds(session: Any, erp: Tensor, cube: Tensor) -> dict[str, Any]:
    """The inputs an ONNX Runtime session declares (the angle path may have no ``cube``: see the module doc)."""
    available = {"erp": erp.numpy(), "cube": cube.numpy()}
    return {i.name: available[i.name] for i in session.get_inputs()}


def run_exported(path: Path, inputs: tuple[Tensor, Tensor]) -> list[Tensor]:
    """Outputs of an exported file (ONNX via ONNX Runtime on the CPU, TorchScript via torch.jit.load)."""
    if path.suffix == ".onnx":
        import onnxruntime as ort

        session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        feeds = onnx_feeds(session, *inputs)
        return [torch.from_numpy(v) for v in session.run(None, feeds)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # torch 2.13 deprecates TorchScript; it still works
        module = torch.jit.load(str(path), map_location="cpu")
    with torch.no_grad():
        out = module(*inputs)
    return list(out) if isinstance(out, tuple | list) else [out]


def parity(module: nn.Module, path: Path, outputs: list[str], inputs: tuple[Tensor, Tensor]) -> dict[str, float]:
    """Maximum absolute difference per output between the eager module and the exported file."""
    with torch.no_grad():
        eager = module(*inputs)
    eager = list(eager) if isinstance(eager, tuple | list) else [eager]
    exported = run_exported(path, inputs)
    return {name: float((a - b).abs().max()) for name, a, b in zip(outputs, eager, exported, strict=True)}


def export(
    ckpt: str | Path,
    fmt: str = "onnx",
    out: str | Path | None = None,
    *,
    what: str = "both",
    batch: int = 1,
    opset: int = OPSET,
    check: bool = True,
) -> dict[str, Any]:
    """Export a checkpoint's angle path and/or full model; returns ``{graph: {"path", "parity"?}}``."""
    if fmt not in FORMATS:
        raise ValueError(f"--format {fmt!r}: choose one of {sorted(FORMATS)}")
    ckpt = Path(ckpt).expanduser()
    net, hparams = load_checkpoint(ckpt)
    out_dir = Path(out).expanduser() if out is not None else ckpt.parent
    out_dir.mkdir(parents=True, exist_ok=True)
    inputs = example_inputs(net.img_height, batch)
    check_inputs = example_inputs(net.img_height, 2, seed=1)  # another batch size: the batch axis is dynamic
    result: dict[str, Any] = {"ckpt": str(ckpt), "format": fmt, "network": hparams, "graphs": {}}
    for name, (module, outputs) in graphs(net, what).items():
        path = out_dir / f"{ckpt.stem}.{name}{FORMATS[fmt]}"
        try:
            if fmt == "onnx":
                export_onnx(module, inputs, path, outputs, opset)
            else:
                export_torchscript(module, inputs, path)
        except Exception as error:  # noqa: BLE001 - tracer/exporter errors of any type: say which graph failed
            raise RuntimeError(
                f"{ckpt}: exporting the {name} graph ({describe_network(hparams)}) to {fmt} failed: "
                f"{type(error).__name__}: {error}"
            ) from error
        entry: dict[str, Any] = {"path": str(path), "outputs": outputs}
        if check and (fmt == "torchscript" or has_onnxruntime()):
            entry["parity"] = parity(module, path, outputs, check_inputs)
        result["graphs"][name] = entry
    return result
