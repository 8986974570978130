"""What the report's Markdown side (:mod:`upright.report.cli`) and its HTML page (:mod:`upright.report.html`) share:
the :class:`Report` a build wrote and the naming helpers of its files."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from upright.report import tables as T
from upright.report.jobs import Multirun

__all__ = ["Report", "job_labels", "relative_path", "safe_name"]


@dataclass
class Report:
    """What :func:`build_report` wrote."""

    markdown: Path
    csvs: list[Path] = field(default_factory=list)
    plots: list[Path] = field(default_factory=list)
    run: Multirun | None = None
    tables: dict[str, list[T.Table]] = field(default_factory=dict)
    html: Path | None = None


def safe_name(name: str) -> str:
    """``name`` as a file-name part: runs of other characters than letters, digits, ``_.-`` become ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "job"


def relative_path(path: Path, start: Path) -> str:
    """``path`` relative to ``start``, in POSIX form (as a link in the report)."""
    try:
        return Path(os.path.relpath(path, start)).as_posix()
    except ValueError:  # another drive (Windows)
        return path.as_posix()


def job_labels(groups: dict[str, list[T.Table]]) -> dict[int, str]:
    """``{id(job): the label of its first table row}`` over every table of the report."""
    labels: dict[int, str] = {}
    for tables in groups.values():
        for table in tables:
            for row in table.rows:
                if row.job is not None:
                    labels.setdefault(id(row.job), row.label)
    return labels
