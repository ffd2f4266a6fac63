"""Writing a bench's results: one CSV, written atomically (a killed run leaves the old file).

Every row carries where it was measured, in three columns before the bench's own: ``date`` (ISO
date), ``commit`` (``git rev-parse --short HEAD`` of this checkout, or "unknown") and ``machine``
(the CPU model and core count). ``bench/report.py`` (``make bench-report``) turns the CSVs into
docs/results.md.
"""

from __future__ import annotations

import csv
import datetime
import functools
import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STAMP = ("date", "commit", "machine")


@functools.cache
def commit() -> str:
    """The short hash of this checkout's HEAD, or "unknown" (no git, not a checkout)."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    text = out.stdout.strip()
    return text if out.returncode == 0 and text else "unknown"


@functools.cache
def machine() -> str:
    """The CPU model (``model name`` of /proc/cpuinfo, else ``platform.processor()`` or the
    architecture) and the number of cores this process may use."""
    model = " ".join((_cpuinfo_model() or platform.processor() or platform.machine() or "unknown CPU").split())
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 0
    return f"{model}, {cores} cores"


def _cpuinfo_model() -> str:
    """The CPU model line of /proc/cpuinfo (``model name``, ``Hardware`` or ``cpu model``), or ""."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith(("model name", "hardware", "cpu model")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        return ""
    return ""


def stamp() -> dict:
    """The three columns every row gets: today's ISO date, the commit and the machine."""
    return {"date": datetime.date.today().isoformat(), "commit": commit(), "machine": machine()}


def write_csv(rows: list[dict], out: Path, fields: list[str] | None = None) -> None:
    """``rows`` to ``out`` as CSV with the columns ``fields`` (default: the keys of the rows, in
    the order they first appear; keys outside ``fields`` are left out, missing ones left empty),
    after the ``date``, ``commit`` and ``machine`` columns (``stamp``; a row's own values of them
    are kept), through a temporary file beside it."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if fields is None:
        fields = list(dict.fromkeys(k for row in rows for k in row))
    columns = list(STAMP) + [f for f in fields if f not in STAMP]
    here = stamp()
    tmp = out.with_suffix(out.suffix + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore", restval="")
        w.writeheader()
        w.writerows({**here, **row} for row in rows)
    os.replace(tmp, out)
