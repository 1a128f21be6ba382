"""Small result-file helpers shared by the CLI, the scorecard and the benchmark scripts."""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np


def strict_json(v: Any) -> Any:
    """A JSON-ready copy of ``v``: non-finite floats become ``None`` (strict JSON has no
    NaN or Infinity), numpy scalars and arrays plain Python, tuples lists."""
    if isinstance(v, dict):
        return {str(k): strict_json(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [strict_json(x) for x in v]
    if isinstance(v, np.ndarray):
        return strict_json(v.tolist())
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    if v is None or isinstance(v, str):
        return v
    return str(v)


def dumps_strict(obj: Any, indent: int | None = 2) -> str:
    """``json.dumps`` of :func:`strict_json` (``allow_nan=False``: NaN can never slip out)."""
    return json.dumps(strict_json(obj), indent=indent, allow_nan=False)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a unique temporary path beside ``path``; on success rename it onto ``path``.

    Concurrent writers each use their own temporary file, so the result is always one
    writer's whole file, never a mix. Makes the parent folders.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_figure(fig: Any, path: str | Path, dpi: int = 110) -> Path:
    """Lay out a matplotlib figure, write it as PNG atomically (:func:`atomic_path`, parent
    folders made) and close it; returns ``path``."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return Path(path)


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented strict JSON atomically (:func:`atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(dumps_strict(obj))
    return Path(path)


def write_columns_csv(path: str | Path, columns: dict[str, np.ndarray]) -> Path:
    """Tidy wide CSV: one row per time step, one column per signal (units in the names).

    Values are written with 9 significant digits, atomically (:func:`atomic_path`).
    """
    p = Path(path)
    names = list(columns)
    data = np.column_stack([columns[k] for k in names])
    with atomic_path(p) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in data:
            w.writerow([f"{x:.9g}" for x in row])
    return p
