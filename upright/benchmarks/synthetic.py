"""`upright benchmark synthetic`: rendering speed of the embedded synthetic panoramas, on ONE CPU thread.

The synthetic set is rendered on the fly by DataLoader workers, each single-threaded, so the figure that
matters is panoramas per second per core at the training resolution (256×512). Target: at least 20/s.
Every kind is timed over the same indices; "mixed" is ``kind=None`` (the default training mix).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from upright.benchmarks.common import print_table, save_json
from upright.synthetic import KINDS, render

TARGET_PER_SECOND = 20.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--count", type=int, default=40, help="panoramas rendered per kind")
    parser.add_argument("--height", type=int, default=256, help="ERP height (width 2·height)")
    parser.add_argument("--clutter", type=float, default=0.0, help="render(clutter=…): extra objects per scene")
    parser.add_argument("--lighting", type=float, default=0.0, help="render(lighting=…): P(cast shadows)")
    parser.add_argument("--json", default=None, help="also save the numbers here")


def _time_kind(kind: str | None, count: int, height: int, **levers: float) -> dict[str, float]:
    render(10_000, kind=kind, height=height, **levers)  # warm-up: direction grid cache, allocator
    times, cpu = [], time.process_time()
    for index in range(count):
        t0 = time.perf_counter()
        render(index, kind=kind, height=height, **levers)
        times.append(time.perf_counter() - t0)
    cpu = (time.process_time() - cpu) / count
    mean = sum(times) / count
    return {
        "per_second": 1.0 / mean,
        "ms_mean": 1e3 * mean,
        "ms_median": 1e3 * statistics.median(times),
        "ms_max": 1e3 * max(times),
        "cpu_ms": 1e3 * cpu,
    }


def run(args: argparse.Namespace | None = None) -> dict:
    """Time `count` renders per kind at `height`×2·`height` on one thread; print a table, return the numbers.

    Returns ``{"height": h, "threads": 1, "kinds": {kind: {per_second, ms_mean, ms_median, ms_max, cpu_ms}}}``
    with kinds indoor, outdoor, sparse and mixed, plus the ``clutter`` and ``lighting`` levers they were
    rendered with (0: the default scenes).
    """
    args = args or argparse.Namespace(count=40, height=256, json=None)
    if args.count < 1:
        raise ValueError(f"benchmark synthetic: --count must be >= 1, got {args.count}")
    levers = {"clutter": float(getattr(args, "clutter", 0.0)), "lighting": float(getattr(args, "lighting", 0.0))}
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # numpy is single-threaded already; keep torch (direction grid) alike
    try:
        kinds = {kind: _time_kind(kind, args.count, args.height, **levers) for kind in KINDS}
        kinds["mixed"] = _time_kind(None, args.count, args.height, **levers)
    finally:
        torch.set_num_threads(threads)
    rows = [
        [kind, r["per_second"], r["ms_mean"], r["ms_median"], r["ms_max"], r["cpu_ms"]] for kind, r in kinds.items()
    ]
    lever_text = ", ".join(f"{name} {value:g}" for name, value in levers.items() if value)
    print_table(
        ["kind", "panoramas/s", "ms each (mean)", "median", "max", "CPU ms"],
        rows,
        title=f"Synthetic panoramas, {args.height}×{2 * args.height}, 1 thread{', ' + lever_text if lever_text else ''}"
        f" (target ≥ {TARGET_PER_SECOND:g}/s)",
    )
    result = {"height": args.height, "count": args.count, "threads": 1, "kinds": kinds, **levers}
    save_json(getattr(args, "json", None), result)
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    add_arguments(parser)
    run(parser.parse_args())
