"""One module per one-on-one problem; each offers ``grid(config) -> Grid`` (cheap: no arrays),
``memory_bytes(config) -> int`` (the peak memory of its solve, estimated before any grid-sized
allocation) and ``solve(config, progress) -> TableData``."""

from __future__ import annotations

import importlib

PROBLEMS = ("inspection", "tailchase", "waypoint", "obstacle")


def get(name: str):
    """The problem module for ``name`` (imported on demand: keeps ``--help`` fast)."""
    if name not in PROBLEMS:
        raise KeyError(name)
    return importlib.import_module(f"{__name__}.{name}")


def check_memory(name: str, cfg) -> int:
    """Refuse (``GridTooLarge``) a solve of problem ``name`` whose ``memory_bytes`` estimate does not
    fit in the memory available, before anything grid-sized exists. Returns the estimate (bytes)."""
    from ..mca.chain import check_bytes

    module = get(name)
    return check_bytes(module.memory_bytes(cfg), module.grid(cfg))
