"""Atomic outputs: temporary names beside the final one, their leftovers, and write failures.

Every writer (tables, figures, simulate folders) writes ``.NAME.tmp-PID`` (or ``.NAME.tmp-PID-...``)
in the final folder and renames it into place, so a killed command never leaves a file under the
final name. A process killed with SIGKILL cannot delete its temporary; the next command writing
NAME removes every ``.NAME.tmp-PID*`` whose process is gone (``clean_stale``).
"""

from __future__ import annotations

import errno
import os
import re
import shutil
from pathlib import Path


class OutputError(Exception):
    """An output could not be written (disk full, read-only, ...): the message names the path."""


def tmp_path(path: Path, tag: str = "") -> Path:
    """The temporary name of ``path`` for this process: ``.NAME.tmp-PID`` (+ ``-tag``)."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}{'-' + tag if tag else ''}")


def pid_alive(pid: int) -> bool:
    """True when a process ``pid`` exists (ours or anyone's)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale(path: Path) -> list[Path]:
    """Remove the temporaries of ``path`` left by processes that no longer run; returns them."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        return []
    pat = re.compile(re.escape(f".{path.name}.tmp-") + r"(\d+)")
    removed = []
    for p in folder.iterdir():
        m = pat.match(p.name)
        if not m or pid_alive(int(m.group(1))):
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        removed.append(p)
    return removed


_DISK = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded",
         errno.EROFS: "read-only file system", errno.EACCES: "permission denied", errno.EIO: "input/output error",
         errno.EFBIG: "file too large"}


def write_failure(path: Path, exc: BaseException) -> OutputError:
    """An OutputError naming ``path`` for an OSError raised while writing it (h5py's errors carry
    no errno: a full disk is recognised by the free space left)."""
    reason = _DISK.get(getattr(exc, "errno", None) or -1)
    if reason is None:
        try:
            st = os.statvfs(path.parent if str(path.parent) else ".")
            if st.f_bavail * st.f_frsize < 1 << 20:
                reason = _DISK[errno.ENOSPC]
        except OSError:
            pass
    if reason is None:
        reason = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
    return OutputError(f"{path}: cannot write ({reason}); nothing was written")
