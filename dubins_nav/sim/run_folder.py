"""Writing a simulate command's outputs: all files into a temporary folder, then moved into place,
so a failed or interrupted command leaves no partial output."""

from __future__ import annotations

import csv
import json
import os
import shutil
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


def is_run_folder(path: Path) -> bool:
    """True when ``path`` is an empty folder, or a folder a simulate command wrote that holds
    nothing but the files its run.json lists as written: the folders ``simulate -o`` replaces
    whole without --force. A folder forced open by ``--force`` also gets a run.json, but it lists
    only the new files, so the user's files keep it foreign: later runs add files, never remove."""
    path = Path(path)
    if not path.is_dir():
        return False
    try:
        names = {p.name for p in path.iterdir()}
        if not names:
            return True
        meta = json.loads((path / "run.json").read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    if not isinstance(meta, dict) or not isinstance(meta.get("scenario"), str):
        return False
    written = meta.get("files")
    return isinstance(written, list) and names <= {f for f in written if isinstance(f, str)}


def write_meta(folder: Path, meta: dict) -> Path:
    """``folder/run.json``: ``meta`` with ``files``, every name in ``folder`` and run.json itself
    (what ``is_run_folder`` reads back). Written last, once the folder holds every other output."""
    names = sorted({p.name for p in Path(folder).iterdir()} | {"run.json"})
    return write_json(Path(folder) / "run.json", {**meta, "files": names})


@contextmanager
def staged(outdir: Path, whole: bool = True):
    """Yield a temporary folder ``.NAME.tmp-PID`` next to ``outdir``; on success it becomes
    ``outdir``: replacing a folder ``whole`` (an older run's files do not survive), or, with
    ``whole=False`` (a forced folder dubins-nav did not write), moving the files into it. On
    failure it is deleted; leftovers of killed runs are removed by ``atomic.clean_stale``."""
    from ..atomic import clean_stale, tmp_path, write_failure

    outdir = Path(outdir)
    outdir.parent.mkdir(parents=True, exist_ok=True)
    clean_stale(outdir)
    tmp = tmp_path(outdir)
    old = tmp_path(outdir, "old")
    tmp.mkdir()
    try:
        yield tmp
        if not whole:
            outdir.mkdir(parents=True, exist_ok=True)
            for f in sorted(tmp.iterdir()):
                os.replace(f, outdir / f.name)
        elif outdir.exists():
            os.rename(outdir, old)  # two renames: the folder is never half old, half new
            os.rename(tmp, outdir)
        else:
            os.rename(tmp, outdir)
    except OSError as exc:
        if old.exists() and not outdir.exists():
            os.rename(old, outdir)
        raise write_failure(outdir, exc) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.rmtree(old, ignore_errors=True)
