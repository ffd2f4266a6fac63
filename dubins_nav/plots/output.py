"""Writing figure outputs atomically: a temporary name in the same folder, then a rename.

Inside ``batch()`` the renames wait for the end of the block, so a figure's PNG and the CSV behind
it appear together or not at all (a full disk while saving the PNG leaves neither). PNGs carry a
``Software: dubins-nav ...`` text chunk, which is how ``is_figure`` knows a PNG may be replaced.
"""

from __future__ import annotations

import contextvars
import os
import struct
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .. import __version__
from ..atomic import clean_stale, tmp_path, write_failure

SOFTWARE = "dubins-nav"
_PENDING: contextvars.ContextVar[list | None] = contextvars.ContextVar("pending_figures", default=None)


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (figures are written, never shown)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


@contextmanager
def batch():
    """Hold every ``save_png`` / ``save_csv`` / ``save_rows`` rename until the block ends; on an
    exception delete the temporaries instead, so no output of the block appears."""
    pending: list[tuple[Path, Path]] = []
    token = _PENDING.set(pending)
    try:
        yield
        for tmp, final in pending:
            os.replace(tmp, final)
    finally:
        _PENDING.reset(token)
        for tmp, _ in pending:
            tmp.unlink(missing_ok=True)


def _commit(tmp: Path, path: Path) -> None:
    pending = _PENDING.get()
    if pending is None:
        os.replace(tmp, path)
    else:
        pending.append((tmp, path))


@contextmanager
def writing(path: Path, keep_suffix: bool = False):
    """A temporary for ``path``: committed on success, removed on failure; OSError -> OutputError.
    ``keep_suffix``: the temporary ends in ``path``'s extension too, for writers that choose the
    format by the name (Pillow, ffmpeg)."""
    path = Path(path)
    clean_stale(path)
    tmp = tmp_path(path)
    if keep_suffix:
        tmp = tmp.with_name(tmp.name + path.suffix)
    try:
        yield tmp
        _commit(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise write_failure(path, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def save_png(fig, path: Path) -> None:
    """Save a matplotlib figure to ``path`` (130 dpi PNG) without ever leaving a partial file."""
    with writing(path) as tmp:
        fig.savefig(tmp, dpi=130, format="png", metadata={"Software": f"{SOFTWARE} {__version__}"})


def save_csv(path: Path, columns: dict[str, np.ndarray]) -> Path:
    """Write equal-sized arrays as CSV columns (header = the keys), atomically."""
    with writing(path) as tmp:
        np.savetxt(tmp, np.column_stack([np.ravel(v) for v in columns.values()]), delimiter=",",
                   header=",".join(columns), comments="", fmt="%.6g")
    return path


def save_rows(path: Path, rows: list[dict]) -> Path:
    """Rows of dicts as CSV (``sim.run_folder.write_rows``), atomically."""
    from ..sim.run_folder import write_rows

    with writing(path) as tmp:
        write_rows(tmp, rows)
    return path


def is_figure(path: Path) -> bool:
    """True when ``path`` is a PNG that dubins-nav wrote (its ``Software`` text chunk)."""
    try:
        with open(path, "rb") as fh:
            if fh.read(8) != b"\x89PNG\r\n\x1a\n":
                return False
            for _ in range(64):  # text chunks come before the image data
                head = fh.read(8)
                if len(head) < 8:
                    return False
                n, kind = struct.unpack(">I4s", head)
                if kind == b"IDAT" or n > 1 << 20:
                    return False
                body = fh.read(n)
                fh.read(4)
                if kind == b"tEXt" and body.startswith(b"Software\0" + SOFTWARE.encode()):
                    return True
    except OSError:
        return False
    return False


def is_figure_csv(path: Path) -> bool:
    """True when ``path`` is the CSV behind a figure: the PNG of the same name beside it is ours
    (the two are written together; a study's summary.csv has no figure summary.png)."""
    return is_figure(Path(path).with_suffix(".png"))


def csv_has_columns(path: Path, columns: set[str]) -> bool:
    """True when the header line of the CSV ``path`` holds all of ``columns``."""
    try:
        with open(path, newline="") as fh:
            head = fh.readline(1 << 16)
    except (OSError, UnicodeDecodeError):
        return False
    return columns <= {c.strip() for c in head.strip().split(",")}
