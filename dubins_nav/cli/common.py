"""What every command shares: the expected-failure wrapper, signals, and the output rule.

The output rule (every command that writes goes through ``guard_file`` or ``guard_folder``):

- an input of the command (its config, a table it reads, a study folder it plots) is never an
  output, not even with ``--force``;
- a path that does not exist is written; an existing one is replaced only when dubins-nav made it
  as the same kind of output (a table: its ``format`` attribute; a figure: the PNG's ``Software``
  text, and a figure's CSV only beside its PNG; a simulate folder: its ``run.json`` lists every
  file in it), else the command refuses before any work unless ``--force`` is given;
- a simulate folder that is replaced is replaced whole (no stale files of an older run), a forced
  foreign folder only gets the new files added, and stays foreign (its run.json lists the new files
  only, not the user's).
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Annotated

import typer


class Fail(Exception):
    """An expected failure: its message is printed on one line and the exit code is 2."""


class Interrupted(KeyboardInterrupt):
    """SIGTERM / SIGHUP delivered as an interrupt, so every cleanup path that handles Ctrl-C runs."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


ForceOpt = Annotated[bool, typer.Option("--force", help="Replace an existing output that dubins-nav "
                                        "did not write (never an input of the command).")]


def _raise_interrupt(signum, frame):
    raise Interrupted(signum)


def _unraisable(previous):
    """A ``sys.unraisablehook`` that does not let an Interrupted be lost: raised by the handler
    inside a callback whose exceptions Python only prints (a weakref callback of matplotlib's, in
    the middle of drawing frames), the signal is sent again a moment later (from a timer thread:
    sent from here, its handler would run inside this hook), to be raised where it can propagate."""
    import threading

    def hook(unraisable):
        exc = unraisable.exc_value
        if isinstance(exc, Interrupted):
            again = threading.Timer(0.01, os.kill, (os.getpid(), exc.signum))
            again.daemon = True
            again.start()
            return
        previous(unraisable)
    return hook


def _install_signals() -> Callable[[], None]:
    """SIGTERM and SIGHUP raised as Interrupted (and never lost: ``_unraisable``); returns the
    function that puts the previous handlers back."""
    old = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            old[sig] = signal.signal(sig, _raise_interrupt)
        except (ValueError, OSError):  # not the main thread (e.g. some test runners)
            pass
    hook = sys.unraisablehook
    if old:
        sys.unraisablehook = _unraisable(hook)

    def restore() -> None:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        sys.unraisablehook = hook
    return restore


def error_line(text: str) -> str:
    """One stderr line: ``error: ...`` with newlines folded."""
    return "error: " + " ".join(str(text).split())


# the error line a rank other than 0 kept back on MPI ranks (``say``), for ``leave``
_kept: list[str] = []


def say(line: str) -> None:
    """A line on stderr, from rank 0 alone on MPI ranks: the library's expected errors are mostly
    every rank's at once there (bad input: every rank reads the same config; the memory check
    and the solve's refusals are decided together), so the user reads one line, not one per
    rank. The other ranks keep theirs for ``leave``, which says it where the error was that
    rank's alone."""
    from ..mca.ranks import world

    if world().rank == 0:
        typer.echo(line, err=True)
    else:
        _kept.append(line)


# how long a failing rank waits for the others to fail too (``leave``)
LEAVE_SECONDS = 5.0


def leave(code: int) -> None:
    """End a failed command on MPI ranks. Where every rank failed (they meet at a non-blocking
    barrier within LEAVE_SECONDS), they end MPI together and exit ``code``: mpiexec returns it,
    with rank 0's one line. Where the others are still at work, this rank says its kept line and
    exits at once, without MPI's finalize (which would wait for them): mpiexec then ends them."""
    import time

    from mpi4py import MPI

    from ..mca.ranks import world

    sys.stdout.flush()
    sys.stderr.flush()
    request = world().comm.Ibarrier()
    deadline = time.monotonic() + LEAVE_SECONDS
    while not request.Test():
        if time.monotonic() > deadline:
            for line in _kept:
                sys.stderr.write(f"rank {world().rank}: {line}\n")
            sys.stderr.flush()
            os._exit(code)
        time.sleep(0.002)
    MPI.Finalize()
    sys.exit(code)


def fail_on_known(fn):
    """Turn the library's expected errors into one stderr line and exit code 2; SIGTERM and SIGHUP
    are handled like Ctrl-C (nothing is left behind; exit 128 + signal)."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from ..atomic import OutputError
        from ..config import ConfigError
        from ..mca.chain import GridTooLarge
        from ..problems import NoSolution
        from ..sim.engine import ScenarioError
        from ..tables import TableError

        known = (ConfigError, Fail, GridTooLarge, TableError, NoSolution, ScenarioError, OutputError)
        restore = _install_signals()
        try:
            return fn(*args, **kwargs)
        except known as exc:
            say(error_line(exc))
            raise typer.Exit(2) from None
        except MemoryError:
            say(error_line("out of memory; nothing was written (use a smaller grid or fewer runs)"))
            raise typer.Exit(2) from None
        except OSError as exc:  # disk full, read-only folder, ... while writing or reading
            where = exc.filename or "output"
            say(error_line(f"{where}: {exc.strerror or exc}; nothing was written"))
            raise typer.Exit(2) from None
        except KeyboardInterrupt as exc:
            signum = getattr(exc, "signum", signal.SIGINT)
            name = signal.Signals(signum).name
            say(f"interrupted ({name}); nothing was written")
            raise typer.Exit(128 + signum) from None
        finally:
            restore()
    return wrapper


# ---------------------------------------------------------------- the output rule

def _same(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.abspath(a) == os.path.abspath(b)


def _inside(p: Path, folder: Path) -> bool:
    try:
        Path(os.path.realpath(p)).relative_to(os.path.realpath(folder))
        return True
    except ValueError:
        return False


def _writable_parent(path: Path) -> None:
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise Fail(f"{path}: cannot write there ({parent} is not a writable folder)")


def guard_file(path: Path, *, ours: Callable[[Path], bool], what: str, inputs: Iterable[Path] = (),
               force: bool = False, suffix: str | None = None) -> Path:
    """Check, before any work, that ``path`` may be written as ``what`` (e.g. "table") by the rule
    above; ``ours(path)`` says whether an existing file is a ``what`` dubins-nav wrote; ``suffix``
    the only extension accepted. Cleans the path's stale temporaries. Returns ``path``."""
    from ..atomic import clean_stale

    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise Fail(f"{path}: expected a {suffix} file name for the {what} (got "
                   f"{path.suffix or 'no extension'!r})")
    for i in inputs:
        if _same(path, Path(i)):
            raise Fail(f"{path}: is an input of this command; give another output name")
    if path.is_dir():
        raise Fail(f"{path}: is a directory; give a file name such as {path / ('out' + (suffix or '.h5'))}")
    _writable_parent(path)
    if path.exists() or path.is_symlink():
        if not os.access(path, os.W_OK):
            raise Fail(f"{path}: exists and is not writable")
        if not force and not ours(path):
            raise Fail(f"{path}: exists and is not a {what} that dubins-nav wrote; use --force to "
                       "replace it, or another output name")
    clean_stale(path)
    return path


def guard_folder(path: Path, *, ours: Callable[[Path], bool], what: str, inputs: Iterable[Path] = (),
                 force: bool = False) -> bool:
    """Check, before any work, that the output folder ``path`` may be written by the rule above.
    Returns True when it is to be replaced whole (absent, empty or ours), False when forced into a
    folder dubins-nav did not write (new files are added, nothing else is touched)."""
    from ..atomic import clean_stale

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise Fail(f"{path}: exists and is not a folder; give an output folder with -o")
    _writable_parent(path / "x")
    whole = not path.exists() or ours(path)
    for i in inputs:
        i = Path(i)
        if _same(path, i) or (whole and path.exists() and _inside(i, path)):
            raise Fail(f"{path}: holds {i}, an input of this command; give another output folder")
    if not whole and not force:
        raise Fail(f"{path}: exists and is not a {what} that dubins-nav wrote; use --force to "
                   "write into it, or another output folder")
    clean_stale(path)
    return whole
