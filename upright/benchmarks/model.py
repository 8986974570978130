"""Table X on the present device: parameters, GMAC, size, latency and FPS of the network presets.

Counts are thop-style (:mod:`upright.models.complexity`, batch 1, the preset's input size; the paper
preset is 256×512) and come from the real modules built on the meta device. "Size" is MiB of all fp32
parameters. Latency is the median over ``--repeats`` forward passes after ``--warmup`` ones, model forward
only (inputs already on the device), in fp32 and under bf16 autocast; on CUDA timed with CUDA events and a
synchronisation (the paper: 50 warm-up, 200 timed runs on an RTX 3090).

    upright benchmark model --preset paper,small,tiny --device cpu --repeats 3 --json bench.json
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
from pathlib import Path
from typing import Any

import torch

from upright.benchmarks.common import print_table, save_json
from upright.models import build_network
from upright.models.complexity import param_bytes, profile

__all__ = ["PAPER_TABLE_X", "ROWS", "add_arguments", "measure", "run"]

#: (label, preset, variant, alignment); the paper preset gives Table X's three rows.
ROWS: list[tuple[str, str, str, str]] = [
    ("Inclination Only (cnn_only)", "paper", "cnn_only", "imp"),
    ("Full Model (Implicit Align.)", "paper", "full", "imp"),
    ("Full Model (Explicit Align.)", "paper", "full", "exp"),
    ("small full/imp", "small", "full", "imp"),
    ("small full/exp", "small", "full", "exp"),
    ("tiny full/imp", "tiny", "full", "imp"),
]

#: Table X of the paper (RTX 3090): GMAC, params (M), size (MB), latency (ms), FPS.
PAPER_TABLE_X: dict[tuple[str, str], tuple[float, float, float, float, float]] = {
    ("cnn_only", "imp"): (54.42, 102.65, 395, 26.51, 37.72),
    ("full", "imp"): (114.80, 246.71, 946, 48.31, 20.70),
    ("full", "exp"): (112.36, 240.46, 971, 103.43, 9.67),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the benchmark's options to ``parser``."""
    parser.add_argument("--preset", default="paper,small,tiny", help="comma-separated presets (paper,small,tiny)")
    parser.add_argument("--device", default="auto", help="auto (cuda if available), cpu, cuda, cuda:1, ...")
    parser.add_argument("--repeats", type=int, default=None, help="timed runs (default 200 on CUDA, 3 on CPU)")
    parser.add_argument("--warmup", type=int, default=None, help="warm-up runs (default 50 on CUDA, 1 on CPU)")
    parser.add_argument("--batch", type=int, default=1, help="batch size (Table X: 1)")
    parser.add_argument("--dtypes", default="fp32,bf16", help="comma-separated: fp32 and/or bf16 (autocast)")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH", help="also write the results here")


def latency_ms(
    model: torch.nn.Module, args: tuple, device: torch.device, dtype: str, warmup: int, repeats: int
) -> float:
    """Median latency in ms of ``model(*args)``."""
    autocast = torch.autocast(device.type, dtype=torch.bfloat16, enabled=dtype == "bf16")
    cuda = device.type == "cuda"
    times = []
    with torch.inference_mode(), autocast:
        for i in range(warmup + repeats):
            if cuda:
                start, end = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
                torch.cuda.synchronize(device)
                start.record()
                model(*args)
                end.record()
                torch.cuda.synchronize(device)
                ms = start.elapsed_time(end)
            else:
                t0 = time.perf_counter()
                model(*args)
                ms = (time.perf_counter() - t0) * 1e3
            if i >= warmup:
                times.append(ms)
    return statistics.median(times)


def size_row(preset: str, variant: str, alignment: str) -> dict[str, Any]:
    """Table X's size columns of one configuration, counted thop-style on the meta device (batch 1)."""
    with torch.device("meta"):
        meta = build_network(preset, variant=variant, alignment=alignment)
        h = meta.img_height
        counts = profile(meta, torch.empty(1, 3, h, 2 * h), torch.empty(1, 6, 3, h // 2, h // 2))
    return {
        "preset": preset,
        "variant": variant,
        "alignment": alignment,
        "height": h,
        "input": f"{h}x{2 * h}",
        "gmac": counts["macs"] / 1e9,
        "params_m": counts["params"] / 1e6,
        "size_mb": param_bytes(meta) / 2**20,
    }


def measure(
    preset: str,
    variant: str,
    alignment: str,
    *,
    device: torch.device,
    dtypes: list[str],
    warmup: int,
    repeats: int,
    batch: int = 1,
) -> dict[str, Any]:
    """Counts (batch 1) and latencies of one network configuration."""
    row = size_row(preset, variant, alignment)
    h = row["height"]
    torch.manual_seed(0)
    model = build_network(preset, variant=variant, alignment=alignment).to(device).eval()
    erp = torch.rand(batch, 3, h, 2 * h, device=device)
    cube = torch.rand(batch, 6, 3, h // 2, h // 2, device=device)
    for dtype in dtypes:
        ms = latency_ms(model, (erp, cube), device, dtype, warmup, repeats)
        row[f"{dtype}_ms"] = ms
        row[f"{dtype}_fps"] = 1e3 * batch / ms
    del model, erp, cube
    gc.collect()
    if device.type == "cuda":
        torch.cuda.empty_cache()
    ref = PAPER_TABLE_X.get((variant, alignment)) if preset == "paper" else None
    if ref is not None:
        row["paper"] = dict(zip(("gmac", "params_m", "size_mb", "ms", "fps"), ref, strict=True))
    return row


def _table(rows: list[dict[str, Any]], dtypes: list[str], device: str) -> str:
    headers = ["Variant", "Input", "FLOPs (GMAC)", "Params (M)", "Size (MB)"]
    headers += [f"{d} {unit}" for d in dtypes for unit in ("ms", "FPS")]
    table = []
    for r in rows:
        table.append(
            [r["label"], r["input"], f"{r['gmac']:.2f}", f"{r['params_m']:.2f}", f"{r['size_mb']:.1f}"]
            + [f"{r[f'{d}_{unit}']:.2f}" for d in dtypes for unit in ("ms", "fps")]
        )
        if "paper" in r:
            p = r["paper"]
            table.append(
                ["  paper (RTX 3090, fp32)", "256x512", f"{p['gmac']:.2f}", f"{p['params_m']:.2f}", f"{p['size_mb']}"]
                + ([f"{p['ms']:.2f}", f"{p['fps']:.2f}"] if "fp32" in dtypes else [])
                + ["", ""] * (len(dtypes) - ("fp32" in dtypes))
            )
    title = f"Table X on {device} (thop-style counts at batch 1; latency: median model forward)"
    return print_table(headers, table, title=title)


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Benchmark the rows of the requested presets, print Table X, optionally write JSON; return results."""
    from upright.models.checkpoint import resolve_device

    presets = [p.strip() for p in args.preset.split(",") if p.strip()]
    dtypes = [d.strip() for d in args.dtypes.split(",") if d.strip()]
    if bad := sorted(set(dtypes) - {"fp32", "bf16"}):
        raise ValueError(f"--dtypes: unknown {bad}; use fp32 and/or bf16")
    device = resolve_device(args.device)
    cuda = device.type == "cuda"
    warmup = args.warmup if args.warmup is not None else (50 if cuda else 1)
    repeats = args.repeats if args.repeats is not None else (200 if cuda else 3)
    described = torch.cuda.get_device_name(device) if cuda else f"cpu ({torch.get_num_threads()} threads)"
    rows = []
    for label, preset, variant, alignment in ROWS:
        if preset in presets:
            row = measure(
                preset,
                variant,
                alignment,
                device=device,
                dtypes=dtypes,
                warmup=warmup,
                repeats=repeats,
                batch=args.batch,
            )
            rows.append({"label": label, **row})
    result = {
        "device": described,
        "torch": torch.__version__,
        "warmup": warmup,
        "repeats": repeats,
        "batch": args.batch,
        "rows": rows,
    }
    _table(rows, dtypes, described)
    save_json(args.json, result)
    return result


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """``python -m upright.benchmarks.model``."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    main()
