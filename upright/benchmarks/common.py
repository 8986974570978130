"""Helpers shared by the benchmark scripts: timing and table printing."""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Callable, Sequence
from pathlib import Path


def time_call(fn: Callable[[], object], *, repeats: int = 10, warmup: int = 2, min_seconds: float = 0.0) -> float:
    """Median wall-clock seconds of ``fn()`` over ``repeats`` runs after ``warmup`` runs."""
    for _ in range(warmup):
        fn()
    times = []
    start = time.perf_counter()
    while len(times) < repeats or time.perf_counter() - start < min_seconds:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def print_table(headers: Sequence[str], rows: Sequence[Sequence[object]], title: str | None = None) -> str:
    """Print (and return) a GitHub-markdown table."""

    def fmt(value: object) -> str:
        if isinstance(value, float):
            return f"{value:,.1f}" if abs(value) >= 100 else f"{value:.3g}"
        return str(value)

    lines = [f"### {title}", ""] if title else []
    lines += ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    text = "\n".join(lines)
    print(text, flush=True)
    return text


def save_json(path: str | Path | None, data: dict) -> None:
    """Write ``data`` as JSON to ``path`` (nothing when ``path`` is empty), with the machine it was measured on
    (:func:`upright.runs.machine_identity`) unless ``data`` already names one: speeds are a machine's."""
    if path:
        from upright.runs import machine_identity

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text(json.dumps({**data, "machine": data.get("machine") or machine_identity()}, indent=2))
        print(f"saved {path}")
