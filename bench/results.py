"""Writing a bench's results: one CSV, written atomically (a killed run leaves the old file)."""

from __future__ import annotations

import csv
import os
from pathlib import Path


def write_csv(rows: list[dict], out: Path, fields: list[str] | None = None) -> None:
    """``rows`` to ``out`` as CSV with the columns ``fields`` (default: the first row's keys; keys
    outside them are left out), through a temporary file beside it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields or list(rows[0]), extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out)
