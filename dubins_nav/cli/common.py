"""What every command shares: the expected-failure wrapper and output checks."""

from __future__ import annotations

import os
from pathlib import Path

import typer


class Fail(Exception):
    """An expected failure: its message is printed on one line and the exit code is 2."""


def fail_on_known(fn):
    """Turn the library's expected errors into one stderr line and exit code 2."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from ..config import ConfigError
        from ..mca.chain import GridTooLarge
        from ..problems.tailchase import NoControl
        from ..sim.engine import ScenarioError
        from ..tables import TableError

        known = (ConfigError, Fail, GridTooLarge, TableError, NoControl, ScenarioError)
        try:
            return fn(*args, **kwargs)
        except known as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2) from None
        except KeyboardInterrupt:
            typer.echo("interrupted; nothing was written", err=True)
            raise typer.Exit(130) from None
    return wrapper


def check_writable(path: Path) -> None:
    """Fail early (before a long solve) when ``path`` cannot be written."""
    if path.is_dir():
        raise Fail(f"{path}: is a directory; give a file name such as {path / 'table.h5'}")
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise Fail(f"{path}: cannot write there ({parent} is not a writable directory)")
    if path.exists() and not os.access(path, os.W_OK):
        raise Fail(f"{path}: exists and is not writable")


def check_dir(path: Path) -> None:
    """Fail early when the output folder ``path`` cannot be created or written."""
    if path.exists() and not path.is_dir():
        raise Fail(f"{path}: exists and is not a folder; give an output folder with -o")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise Fail(f"{path}: cannot write there ({parent} is not a writable folder)")
