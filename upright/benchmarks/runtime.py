"""Deployment runtime: eager PyTorch vs ONNX Runtime per preset/variant, data pipeline, full-resolution correction.

Three tables for the present device:

1. Table X columns (GMAC, params, size; thop-style counts at batch 1) for each preset/variant row of
   :data:`upright.benchmarks.model.ROWS` (or ``--variants``), with the median latency and FPS of the full model
   forward in eager PyTorch fp32 and in ONNX Runtime (the graph ``upright export`` writes, exported here from
   a randomly initialised network of the same architecture) side by side, and the max |Δangle| between them.
2. Data pipeline: the training loader (decode + resize + batch transform, :mod:`upright.benchmarks.geometry`)
   and the ``upright predict`` input path (decode a full-resolution JPEG, area-resize to the network input,
   cubemap), images/s.
3. Full-resolution correction at ``--full-height`` × 2·``--full-height`` (default 2048×4096): megapixels/s of
   :func:`upright.geometry.correct` (float tensor) and of the uint8 → uint8 path ``upright predict`` uses.

    upright benchmark runtime                                   # tiny + small on CPU
    upright benchmark runtime --preset paper --device cuda --json runtime.json
"""

from __future__ import annotations

import argparse
import gc
import tempfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch

from upright.benchmarks.common import print_table, save_json, time_call

__all__ = ["add_arguments", "correction_rates", "pipeline_rates", "run", "runtime_row"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the benchmark's options to ``parser``."""
    parser.add_argument("--preset", default="tiny,small", help="comma-separated presets (tiny,small; paper allowed)")
    parser.add_argument(
        "--variants",
        default="",
        help="comma-separated variants (full,cnn_only,...) with implicit alignment; default: Table X rows",
    )
    parser.add_argument("--device", default="auto", help="auto (cuda if available), cpu, cuda, ...")
    parser.add_argument("--repeats", type=int, default=None, help="timed runs (default 100 on CUDA, 5 on CPU)")
    parser.add_argument("--warmup", type=int, default=None, help="warm-up runs (default 20 on CUDA, 2 on CPU)")
    parser.add_argument("--batch", type=int, default=1, help="batch size (Table X: 1)")
    parser.add_argument("--full-height", type=int, default=2048, help="height of the full-resolution correction")
    parser.add_argument("--pipeline-files", type=int, default=24, help="JPEGs for the training-loader row")
    parser.add_argument("--workers", type=int, default=2, help="DataLoader workers for the training-loader row")
    parser.add_argument("--no-ort", action="store_true", help="skip ONNX Runtime (eager only)")
    parser.add_argument("--skip-pipeline", action="store_true", help="skip the data-pipeline table")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help="also write the results here")


def _rows(presets: list[str], variants: list[str]) -> list[tuple[str, str, str, str]]:
    from upright.benchmarks.model import ROWS

    if variants:
        return [(f"{p} {v}/imp", p, v, "imp") for p in presets for v in variants]
    return [row for row in ROWS if row[1] in presets]


def _ort_session(path: Path, device: torch.device):
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = torch.get_num_threads()
    # No busy-waiting threads between runs: they would steal the CPU from the eager timings of the next rows.
    options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    providers = ["CPUExecutionProvider"]
    if device.type == "cuda" and "CUDAExecutionProvider" in ort.get_available_providers():
        providers.insert(0, "CUDAExecutionProvider")
    session = ort.InferenceSession(str(path), options, providers=providers)
    return session, session.get_providers()[0]


def runtime_row(
    preset: str,
    variant: str,
    alignment: str,
    *,
    device: torch.device,
    warmup: int,
    repeats: int,
    batch: int = 1,
    ort: bool = True,
) -> dict[str, Any]:
    """Counts, eager and ONNX Runtime latency (and their max |Δangle|) of one network configuration."""
    from upright.benchmarks.model import latency_ms, size_row
    from upright.export import FullModel, example_inputs, export_onnx, onnx_feeds
    from upright.models import build_network

    row = size_row(preset, variant, alignment)
    h = row["height"]
    torch.manual_seed(0)
    net = build_network(preset, variant=variant, alignment=alignment).eval()
    erp, cube = example_inputs(h, batch)
    model = FullModel(net.to(device)).eval()
    row["eager_ms"] = latency_ms(model, (erp.to(device), cube.to(device)), device, "fp32", warmup, repeats)
    row["eager_fps"] = 1e3 * batch / row["eager_ms"]
    if ort:
        model = FullModel(net.cpu()).eval()
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "full.onnx"
            try:
                export_onnx(model, (erp, cube), path, model.outputs, opset=17)
            except Exception as error:  # noqa: BLE001 - report the row's export failure, benchmark the others
                row["ort_error"] = f"{type(error).__name__}: {error}"
                print(f"{preset} {variant}/{alignment}: ONNX export failed ({row['ort_error']}); eager only")
                return _finish(row, device)
            session, provider = _ort_session(path, device)
            feeds = onnx_feeds(session, erp, cube)
            seconds = time_call(lambda: session.run(None, feeds), repeats=repeats, warmup=warmup)
            outputs = session.run(None, feeds)
            with torch.no_grad():
                eager = model(erp, cube)
            if "angles" in model.outputs:
                k = model.outputs.index("angles")
                row["max_dangle_deg"] = float((torch.from_numpy(outputs[k]) - eager[k]).abs().max())
            row["ort_ms"] = seconds * 1e3
            row["ort_fps"] = batch / seconds
            row["ort_provider"] = provider
            del session
    return _finish(row, device)


def _finish(row: dict[str, Any], device: torch.device) -> dict[str, Any]:
    gc.collect()
    if device.type == "cuda":
        torch.cuda.empty_cache()
    return row


def _jpeg(height: int, path: Path) -> None:
    rng = np.random.default_rng(0)
    coarse = rng.integers(0, 255, (height // 16, height // 8, 3), dtype=np.uint8)
    image = cv2.resize(coarse, (2 * height, height), interpolation=cv2.INTER_LINEAR)
    image = cv2.add(image, rng.integers(0, 30, image.shape, dtype=np.uint8))  # realistic JPEG sizes
    cv2.imwrite(str(path), image, [cv2.IMWRITE_JPEG_QUALITY, 95])


def pipeline_rates(args: argparse.Namespace, net_height: int = 128) -> dict[str, float]:
    """images/s of the training loader and of the predict input path (full-res JPEG → network input + cube)."""
    from upright.api import network_input
    from upright.benchmarks.geometry import pipeline_rate
    from upright.data.io import read_rgb
    from upright.geometry import erp_to_cube

    rates = {"train_loader_256x512": pipeline_rate(args.pipeline_files, 256, 6, args.workers)}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "pano.jpg"
        _jpeg(args.full_height, path)

        def predict_input() -> None:
            small = network_input(read_rgb(path), net_height)
            erp = torch.from_numpy(small).permute(2, 0, 1)[None].float().div_(255.0)
            erp_to_cube(erp, net_height // 2)

        rates[f"predict_input_{args.full_height}x{2 * args.full_height}"] = 1.0 / time_call(
            predict_input, repeats=3, warmup=1
        )
    return rates


def correction_rates(height: int, device: torch.device, repeats: int = 3) -> dict[str, float]:
    """Megapixels/s of full-resolution angle compensation (float tensor and uint8 → uint8)."""
    from upright.geometry import correct, correct_uint8

    megapixels = height * 2 * height / 1e6
    rng = np.random.default_rng(0)
    coarse = rng.integers(0, 255, (height // 16, height // 8, 3), dtype=np.uint8)
    image = cv2.resize(coarse, (2 * height, height), interpolation=cv2.INTER_LINEAR)
    tensor = torch.from_numpy(image).to(device).permute(2, 0, 1)[None].float().div_(255.0).contiguous()

    def sync() -> None:
        if device.type == "cuda":
            torch.cuda.synchronize(device)

    def float_path() -> None:
        with torch.no_grad():
            correct(tensor, 23.0, -41.0)
        sync()

    rates = {"correct_float": megapixels / time_call(float_path, repeats=repeats, warmup=1)}
    rates["correct_uint8"] = megapixels / time_call(
        lambda: correct_uint8(image, 23.0, -41.0, device=device), repeats=repeats, warmup=1
    )
    return rates


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the three tables, print them, optionally write JSON; return the results."""
    from upright.models.checkpoint import resolve_device

    presets = [p.strip() for p in args.preset.split(",") if p.strip()]
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    device = resolve_device(args.device)
    cuda = device.type == "cuda"
    warmup = args.warmup if args.warmup is not None else (20 if cuda else 2)
    repeats = args.repeats if args.repeats is not None else (100 if cuda else 5)
    described = torch.cuda.get_device_name(device) if cuda else f"cpu ({torch.get_num_threads()} threads)"
    use_ort = not args.no_ort
    if use_ort:
        try:
            import onnxruntime  # noqa: F401
        except ImportError:
            print("onnxruntime not installed: pip install onnxruntime (dev extra) for the ONNX Runtime columns")
            use_ort = False

    rows = []
    for label, preset, variant, alignment in _rows(presets, variants):
        row = runtime_row(
            preset, variant, alignment, device=device, warmup=warmup, repeats=repeats, batch=args.batch, ort=use_ort
        )
        rows.append({"label": label, **row})
    headers = ["Variant", "Input", "FLOPs (GMAC)", "Params (M)", "Size (MB)", "eager ms", "eager FPS"]
    if use_ort:
        headers += ["ORT ms", "ORT FPS", "max Δangle (°)"]
    table = []
    for r in rows:
        line = [r["label"], r["input"], f"{r['gmac']:.2f}", f"{r['params_m']:.2f}", f"{r['size_mb']:.1f}"]
        line += [f"{r['eager_ms']:.2f}", f"{r['eager_fps']:.2f}"]
        if use_ort and "ort_ms" in r:
            line += [f"{r['ort_ms']:.2f}", f"{r['ort_fps']:.2f}", f"{r.get('max_dangle_deg', float('nan')):.1e}"]
        elif use_ort:
            line += ["export failed", "", ""]
        table.append(line)
    provider = rows[0].get("ort_provider", "") if rows else ""
    title = f"Runtime on {described}: full model forward, batch {args.batch}, eager fp32 vs ONNX Runtime {provider}"
    print_table(headers, table, title=title)

    result: dict[str, Any] = {
        "device": described,
        "torch": torch.__version__,
        "warmup": warmup,
        "repeats": repeats,
        "batch": args.batch,
        "rows": rows,
    }
    if use_ort:
        import onnxruntime

        result["onnxruntime"] = onnxruntime.__version__
    if not args.skip_pipeline:
        pipeline = pipeline_rates(args)
        result["pipeline_images_per_second"] = pipeline
        print_table(["pipeline", "images/s"], [[k, f"{v:.2f}"] for k, v in pipeline.items()], title="Data pipeline")
    h = args.full_height
    correction = correction_rates(h, device)
    result["correction_megapixels_per_second"] = {**correction, "height": h, "width": 2 * h}
    print_table(
        ["correction", "MP/s", "s/image"],
        [[k, f"{v:.1f}", f"{h * 2 * h / 1e6 / v:.3f}"] for k, v in correction.items()],
        title=f"Full-resolution angle compensation, {h}×{2 * h}, on {described}",
    )
    save_json(args.json, result)
    return result


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """``python -m upright.benchmarks.runtime``."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    main()
