"""One module per one-on-one problem; each offers ``solve(config, progress) -> TableData``."""

from __future__ import annotations

import importlib

PROBLEMS = ("inspection", "tailchase", "waypoint", "obstacle", "tracking")


def get(name: str):
    """The problem module for ``name`` (imported on demand: keeps ``--help`` fast)."""
    if name not in PROBLEMS:
        raise KeyError(name)
    return importlib.import_module(f"{__name__}.{name}")
