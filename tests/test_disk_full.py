"""A full disk while a solve, a simulate or a figure writes: one ``error:`` line naming the output,
exit 2, and nothing left behind (no table, no folder, no CSV without its PNG, no temporary).
Needs a small tmpfs (``mount -t tmpfs``, root); skipped with the reason where it is not allowed."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT, TINY, run_cli


@pytest.fixture
def full_disk(tmp_path):
    """A 2 MiB tmpfs, filled by a ballast file up to ``leave(kib)`` KiB of free space."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    try:
        res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True,
                             text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired) as exc:
        pytest.skip(f"cannot run mount: {exc}")
    if res.returncode != 0:
        pytest.skip(f"mount -t tmpfs not permitted here: {res.stderr.strip()}")

    def leave(kib: int) -> Path:
        st = os.statvfs(mnt)
        free = st.f_bavail * st.f_frsize
        with open(mnt / "ballast", "wb") as fh:
            fh.write(b"\0" * max(free - kib * 1024, 0))
        return mnt

    yield leave
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=20)


def _check(capsys, code, name):
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1, err
    assert lines[0].startswith("error: ") and name in lines[0] and "no space left" in lines[0], lines[0]
    assert "Traceback" not in err


def _sets(items):
    return [a for s in items for a in ("--set", s)]


def test_a_full_disk_during_the_table_write_leaves_no_table(full_disk, capsys):
    disk = full_disk(8)
    code = run_cli("solve", "inspection", ROOT / "configs/demo/inspection.yaml", "-o", disk / "t.h5", "-q",
                   *_sets(TINY["inspection"]))
    _check(capsys, code, "t.h5")
    assert sorted(p.name for p in disk.iterdir()) == ["ballast"]


def test_a_full_disk_during_a_simulate_leaves_no_folder(full_disk, tiny_tables, capsys):
    disk = full_disk(4)
    code = run_cli("simulate", "duel", ROOT / "configs/ch4_duel_mc.yaml", "-o", disk / "run", "-q",
                   "--set", f"table={tiny_tables['tailchase']}", "--set", "timing.max_time=20")
    _check(capsys, code, "run")
    assert sorted(p.name for p in disk.iterdir()) == ["ballast"]


def test_a_full_disk_during_a_figure_leaves_neither_png_nor_csv(full_disk, tiny_tables, capsys):
    disk = full_disk(24)  # room for the CSV (about 6 KiB), not for the PNG
    code = run_cli("figures", "time-map", tiny_tables["inspection"], "-o", disk / "map.png")
    _check(capsys, code, "map.png")
    assert sorted(p.name for p in disk.iterdir()) == ["ballast"]
