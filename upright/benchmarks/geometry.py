"""`upright benchmark geometry`: our batched geometry against pyequilib and py360convert, one process.

Each of our rows is timed alternately with its reference in ``--repeats`` rounds (≥ 0.25 s per side and
round), and the ratio is the median of the per-round speed ratios with its IQR and range: a shared machine's
load changes over minutes, not within one round. OpenCV's uint8 ``remap`` with a cached map is the CPU limit
of a tilt, timed beside the tilt and the batch transform.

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
from upright.geometry import directions_to_pixels, erp_directions, erp_to_cube, rotation_matrix, tilt
from upright.models.checkpoint import resolve_device


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--height", type=int, default=256, help="ERP height (width 2·height)")
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=10, help="interleaved rounds (each pair timed alternately)")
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


def _remap_reference(images: torch.Tensor, pitch: torch.Tensor, roll: torch.Tensor) -> Callable[[], object]:
    """The CPU limit of a tilt: OpenCV's uint8 ``remap`` of each image with its map built once (cached)."""
    h, w = images.shape[-2:]
    uint8 = [np.ascontiguousarray((x.permute(1, 2, 0).numpy() * 255).astype(np.uint8)) for x in images]
    maps = []
    for p, r in zip(pitch.tolist(), roll.tolist(), strict=True):
        dirs = erp_directions(h, w, dtype=torch.float64) @ rotation_matrix(p, r).double()  # Rᵀ·d, row vectors
        i, j = directions_to_pixels(dirs, h, w)
        maps.append(cv2.convertMaps(j.float().numpy(), i.float().numpy(), cv2.CV_16SC2))
    return lambda: [
        cv2.remap(x, m1, m2, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
        for x, (m1, m2) in zip(uint8, maps, strict=True)
    ]


def interleaved(pairs: dict[str, tuple[Callable[[], object], Callable[[], object]]], rounds: int, seconds: float):
    """Time each (ours, reference) pair alternately, ``rounds`` times: per round the ratio of the two speeds.

    On a shared machine the load changes over minutes; timing both sides of a ratio within the same second
    cancels most of it. Returns ``{name: (our seconds per call [rounds], reference seconds [rounds])}``.
    """
    out: dict[str, tuple[list[float], list[float]]] = {name: ([], []) for name in pairs}
    for ours, theirs in pairs.values():  # warm-up: caches, grids, thread pools
        ours(), theirs()
    for _ in range(rounds):
        for name, (ours, theirs) in pairs.items():
            out[name][0].append(time_call(ours, repeats=1, warmup=0, min_seconds=seconds))
            out[name][1].append(time_call(theirs, repeats=1, warmup=0, min_seconds=seconds))
    return out


def ratio_stats(ours: list[float], theirs: list[float]) -> dict[str, float]:
    """Median, quartiles and range of the per-round speed ratios (reference seconds / our seconds)."""
    ratios = np.asarray(theirs) / np.asarray(ours)
    q25, median, q75 = np.percentile(ratios, [25, 50, 75])
    return {"median": float(median), "q25": float(q25), "q75": float(q75), "min": float(ratios.min()),
            "max": float(ratios.max()), "rounds": int(ratios.size)}  # fmt: skip


def run(args: argparse.Namespace | None = None) -> dict:
    defaults = {"height": 256, "batch": 8, "repeats": 10, "pipeline_files": 48, "workers": 2, "device": "cpu"}
    args = args or argparse.Namespace(**defaults, json=None)
    h, b = args.height, args.batch
    device = resolve_device(args.device)
    images = _test_batch(b, h)
    pitch = torch.linspace(-80, 80, b)
    roll = torch.linspace(60, -60, b)
    face = h // 2
    rounds = max(int(getattr(args, "rounds", 0) or args.repeats), 1)
    seconds = 0.25 if rounds > 1 else 0.0

    def on(fn: Callable[[], object]) -> Callable[[], object]:
        """``fn`` waiting for a GPU's queued work before the clock is read."""

        def timed() -> None:
            fn()
            if device.type == "cuda":
                torch.cuda.synchronize(device)

        return timed

    on_device = images.to(device)
    pitch_on, roll_on = pitch.to(device), roll.to(device)
    ours = {
        "tilt": on(lambda: tilt(on_device, pitch_on, roll_on)),
        "erp_to_cube": on(lambda: erp_to_cube(on_device, face)),
    }
    batch = {"upright": (on_device * 255).to(torch.uint8), "angles": torch.stack([pitch_on, roll_on], 1)}
    transform = BatchTransform()
    ours["batch_transform"] = on(lambda: transform(batch, train=True))
    references: dict[str, Callable[[], object]] = {"cv2_remap_uint8": _remap_reference(images, pitch, roll)}
    rots = [
        {"roll": math.radians(r), "pitch": math.radians(p), "yaw": 0.0}
        for p, r in zip(pitch.tolist(), roll.tolist(), strict=True)
    ]
    try:
        from equilib import equi2equi

        references["equilib_torch"] = lambda: equi2equi(images, rots, mode="bilinear")
    except ImportError:
        print("pyequilib not installed: pip install pyequilib (dev extra) for the comparison")
    try:
        import py360convert

        hwc = [np.ascontiguousarray(x.permute(1, 2, 0).numpy()) for x in images]
        references["py360convert_e2c"] = lambda: [py360convert.e2c(x, face, cube_format="list") for x in hwc]
    except ImportError:
        print("py360convert not installed: pip install py360convert (dev extra) for the comparison")
    # (ours, reference) pairs, timed alternately in rounds; like for like only: both on the CPU
    wanted = [
        ("tilt/equilib_torch", "tilt", "equilib_torch"),
        ("erp_to_cube/py360convert_e2c", "erp_to_cube", "py360convert_e2c"),
        ("tilt/cv2_remap_uint8", "tilt", "cv2_remap_uint8"),
        ("batch_transform/cv2_remap_uint8", "batch_transform", "cv2_remap_uint8"),
    ]
    pairs = {name: (ours[a], references[r]) for name, a, r in wanted if r in references}
    timings = interleaved(pairs, rounds, seconds)
    results: dict[str, float] = {}
    for name, (mine, theirs) in timings.items():
        a, r = name.split("/")
        results.setdefault(a, b / float(np.median(mine)))
        results.setdefault(r, b / float(np.median(theirs)))
    for name, fn in ours.items():  # a row without a reference (none installed)
        if name not in results:
            results[name] = b / time_call(fn, repeats=rounds, min_seconds=seconds)
    stats = {name: ratio_stats(*timings[name]) for name in timings} if device.type == "cpu" else {}
    if "equilib_torch" in references:
        numpy_images = images.numpy()
        results["equilib_numpy"] = b / time_call(lambda: equi2equi(numpy_images, rots, mode="bilinear"), repeats=1)
    results["pipeline"] = pipeline_rate(args.pipeline_files, h, min(b, 6), args.workers)

    def ratio(name: str) -> str:
        s = stats.get(name)
        return f"{s['median']:.2f}× (IQR {s['q25']:.2f}–{s['q75']:.2f}, {s['min']:.2f}–{s['max']:.2f})" if s else "–"

    rows = [["tilt (upright.geometry.tilt)", results["tilt"], ratio("tilt/equilib_torch"), "≥ 5× equilib"]]
    for key, label in [("equilib_torch", "pyequilib equi2equi (torch)"), ("equilib_numpy", "pyequilib (numpy)")]:
        if key in results:
            rows.append([label, results[key], "1.0×" if key == "equilib_torch" else "", ""])
    rows.append(["tilt against the CPU limit", results["tilt"], ratio("tilt/cv2_remap_uint8"), ""])
    rows.append(["cv2.remap uint8, cached map (tilt only)", results["cv2_remap_uint8"], "1.0×", "CPU limit"])
    rows.append(["erp_to_cube", results["erp_to_cube"], ratio("erp_to_cube/py360convert_e2c"), "≥ 1× py360 1.0.4"])
    if "py360convert_e2c" in results:
        rows.append(["py360convert.e2c", results["py360convert_e2c"], "1.0×", ""])
    rows.append(
        ["batch transform (tilt+cube+LUT+aug)", results["batch_transform"], ratio("batch_transform/cv2_remap_uint8"),
         "≥ 300/s"]
    )  # fmt: skip
    rows.append([f"decode+resize+transform ({args.workers} workers)", results["pipeline"], "", "> GPU need"])
    threads = torch.get_num_threads()
    where = f"CPU, {threads} threads" if device.type == "cpu" else f"ours on {device} (references and pipeline: CPU)"
    title = (
        f"Geometry throughput, images/s (median of {rounds} interleaved rounds), {h}×{2 * h}, batch {b}, {where}; "
        "ratio: median per-round speed ratio to the reference timed beside it (IQR, min–max)"
    )
    print_table(["operation", "images/s", "ratio", "target"], rows, title=title)
    record = {"height": h, "batch": b, "threads": threads, "device": str(device), "images_per_second": results,
              "ratios": stats, "method": f"interleaved, {rounds} rounds"}  # fmt: skip
    save_json(args.json, record)
    return results
