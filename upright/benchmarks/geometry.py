"""`upright benchmark geometry`: our batched geometry against pyequilib and py360convert, one process.

Throughput at 256×512, batch 8, on this machine's CPU threads: tilting (vs pyequilib ``equi2equi``), the
cubemap (vs ``py360convert.e2c``), the whole batch transform, and the decode + resize + transform pipeline
over JPEG files through a DataLoader. With ``--device cuda`` our three rows run on the GPU (synchronised
before each clock reading), where the training transform runs (``on_after_batch_transfer``); the references and
the pipeline, which decodes on the CPU, stay on the CPU.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import torch

from upright.benchmarks.common import print_table, save_json, time_call
from upright.data import BatchTransform, FolderPanoramas
from upright.geometry import erp_to_cube, tilt
from upright.models.checkpoint import resolve_device


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--height", type=int, default=256, help="ERP height (width 2·height)")
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--pipeline-files", type=int, default=48, help="JPEGs (2·height × 4·height) to decode")
    parser.add_argument("--workers", type=int, default=2, help="DataLoader workers for the pipeline row")
    parser.add_argument("--device", default="cpu", help="where our geometry runs: cpu (default), cuda, cuda:1, auto")
    parser.add_argument("--json", default=None, help="also save the numbers here")


def _test_batch(batch: int, height: int) -> torch.Tensor:
    generator = torch.Generator().manual_seed(0)
    coarse = torch.rand(batch, 3, height // 16, height // 8, generator=generator)
    return torch.nn.functional.interpolate(coarse, (height, 2 * height), mode="bilinear", align_corners=False)


def pipeline_rate(files: int, height: int, batch: int, workers: int) -> float:
    from torch.utils.data import DataLoader

    transform = BatchTransform()
    with tempfile.TemporaryDirectory() as root:
        image = (_test_batch(1, 2 * height)[0].permute(1, 2, 0).numpy() * 255).astype(np.uint8)
        noise = np.random.default_rng(0).integers(0, 40, image.shape, dtype=np.uint8)  # realistic JPEG sizes
        for k in range(files):
            cv2.imwrite(str(Path(root) / f"{k:04d}.jpg"), np.roll(image + noise, 37 * k, axis=1))
        dataset = FolderPanoramas(root, height=height)
        loader = DataLoader(dataset, batch_size=batch, num_workers=workers, persistent_workers=workers > 0)

        def epoch() -> None:
            for item in loader:
                transform(item, train=True)

        seconds = time_call(epoch, repeats=2, warmup=1)
    return files / seconds


def run(args: argparse.Namespace | None = None) -> dict:
    defaults = {"height": 256, "batch": 8, "repeats": 10, "pipeline_files": 48, "workers": 2, "device": "cpu"}
    args = args or argparse.Namespace(**defaults, json=None)
    h, b = args.height, args.batch
    device = resolve_device(args.device)
    images = _test_batch(b, h)
    pitch = torch.linspace(-80, 80, b)
    roll = torch.linspace(60, -60, b)
    face = h // 2
    results: dict[str, float] = {}

    def rate(fn: Callable[[], object]) -> float:
        """Images per second of ``fn`` on ``device`` (a GPU's queued work is waited for)."""

        def timed() -> None:
            fn()
            if device.type == "cuda":
                torch.cuda.synchronize(device)

        return b / time_call(timed, repeats=args.repeats, min_seconds=1.0)

    on_device = images.to(device)
    pitch_on, roll_on = pitch.to(device), roll.to(device)
    results["tilt"] = rate(lambda: tilt(on_device, pitch_on, roll_on))
    results["erp_to_cube"] = rate(lambda: erp_to_cube(on_device, face))
    batch = {"upright": (on_device * 255).to(torch.uint8), "angles": torch.stack([pitch_on, roll_on], 1)}
    transform = BatchTransform()
    results["batch_transform"] = rate(lambda: transform(batch, train=True))

    rows = []
    try:
        from equilib import equi2equi

        pairs = zip(pitch.tolist(), roll.tolist(), strict=True)
        rots = [{"roll": math.radians(r), "pitch": math.radians(p), "yaw": 0.0} for p, r in pairs]
        results["equilib_torch"] = b / time_call(lambda: equi2equi(images, rots, mode="bilinear"), repeats=3)
        numpy_images = images.numpy()
        results["equilib_numpy"] = b / time_call(lambda: equi2equi(numpy_images, rots, mode="bilinear"), repeats=2)
    except ImportError:
        print("pyequilib not installed: pip install pyequilib (dev extra) for the comparison")
    try:
        import py360convert

        hwc = [np.ascontiguousarray(x.permute(1, 2, 0).numpy()) for x in images]
        results["py360convert_e2c"] = b / time_call(
            lambda: [py360convert.e2c(x, face, cube_format="list") for x in hwc], repeats=3
        )
    except ImportError:
        print("py360convert not installed: pip install py360convert (dev extra) for the comparison")
    results["pipeline"] = pipeline_rate(args.pipeline_files, h, min(b, 6), args.workers)

    def ratio(ours: str, theirs: str) -> str:  # like for like only: both on the CPU
        return f"{results[ours] / results[theirs]:.1f}×" if theirs in results and device.type == "cpu" else "–"

    rows.append(["tilt (upright.geometry.tilt)", results["tilt"], ratio("tilt", "equilib_torch"), "≥ 5× equilib"])
    for key, label in [("equilib_torch", "pyequilib equi2equi (torch)"), ("equilib_numpy", "pyequilib (numpy)")]:
        if key in results:
            rows.append([label, results[key], "1.0×" if key == "equilib_torch" else "", ""])
    rows.append(["erp_to_cube", results["erp_to_cube"], ratio("erp_to_cube", "py360convert_e2c"), "≥ 4× py360"])
    if "py360convert_e2c" in results:
        rows.append(["py360convert.e2c", results["py360convert_e2c"], "1.0×", ""])
    rows.append(["batch transform (tilt+cube+LUT+aug)", results["batch_transform"], "", "≥ 300/s"])
    rows.append([f"decode+resize+transform ({args.workers} workers)", results["pipeline"], "", "> GPU need"])
    threads = torch.get_num_threads()
    where = f"CPU, {threads} threads" if device.type == "cpu" else f"ours on {device} (references and pipeline: CPU)"
    title = f"Geometry throughput, images/s, {h}×{2 * h}, batch {b}, {where}"
    print_table(["operation", "images/s", "ratio", "target"], rows, title=title)
    record = {"height": h, "batch": b, "threads": threads, "device": str(device), "images_per_second": results}
    save_json(args.json, record)
    return results
