"""Writing a simulate command's outputs: all files into a temporary folder, then moved into place,
so a failed or interrupted command leaves no partial output."""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path


def write_rows(path: Path, rows: list[dict], columns: list[str] | None = None) -> Path:
    """Rows of dicts as CSV (columns: the union of keys in first-seen order; missing cells empty)."""
    if columns is None:
        seen: dict[str, None] = {}
        for r in rows:
            seen.update(dict.fromkeys(r))
        columns = list(seen)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, restval="", extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: _cell(v) for k, v in r.items()})
    return path


def _cell(v):
    if isinstance(v, float):
        return f"{v:.9g}"
    return v


def write_json(path: Path, data: dict) -> Path:
    path.write_text(json.dumps(data, indent=2, default=str) + "\n")
    return path


@contextmanager
def staged(outdir: Path):
    """Yield a temporary folder next to ``outdir``; on success move its files into ``outdir``
    (replacing files of the same name), on failure delete it."""
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.tmp-", dir=outdir.parent))
    try:
        yield tmp
        outdir.mkdir(parents=True, exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, outdir / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
