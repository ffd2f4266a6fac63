"""Writing figure outputs atomically: a temporary name in the same folder, then a rename."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def save_png(fig, path: Path) -> None:
    """Save a matplotlib figure to ``path`` (130 dpi) without ever leaving a partial file."""
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        fig.savefig(tmp, dpi=130)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def save_csv(path: Path, columns: dict[str, np.ndarray]) -> Path:
    """Write equal-sized arrays as CSV columns (header = the keys), atomically."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        np.savetxt(tmp, np.column_stack([np.ravel(v) for v in columns.values()]), delimiter=",",
                   header=",".join(columns), comments="", fmt="%.6g")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
