"""One module per one-on-one problem; each offers ``grid(config) -> Grid`` (cheap: no arrays),
``memory_bytes(config) -> int`` (the peak memory of its solve, estimated before any grid-sized
allocation) and ``solve(config, progress) -> TableData``."""

from __future__ import annotations

import importlib

from .. import config  # noqa: F401  (first: it registers the schemas that live beside their problems)

PROBLEMS = ("inspection", "tailchase", "waypoint", "obstacle", "navigation", "tracking")


def get(name: str):
    """The problem module for ``name`` (imported on demand: keeps ``--help`` fast)."""
    if name not in PROBLEMS:
        raise KeyError(name)
    return importlib.import_module(f"{__name__}.{name}")


def check_memory(name: str, cfg) -> int:
    """Refuse (``GridTooLarge``) a solve of problem ``name`` whose ``memory_bytes`` estimate does not
    fit in the memory available, before anything grid-sized exists. Returns the estimate (bytes)."""
    from ..mca.chain import chain_bytes, check_bytes

    module = get(name)
    grid = module.grid(cfg)
    estimate = getattr(module, "memory_bytes", None)
    # a problem without its own estimate gets a generous one: one chain over the whole grid
    # with 8 controls, plus 16 float64 arrays over the grid for the problem's own sets and results
    need = estimate(cfg) if estimate else chain_bytes(grid, [grid.size], 8) + 16 * 8 * grid.size
    return check_bytes(need, grid, fraction=getattr(cfg, "memory_fraction", 0.8))


def preview(name: str, cfg) -> str | None:
    """The line a problem prints before its solve (cells, memory, time), when it has one."""
    module = get(name)
    line = getattr(module, "estimate", None)
    return line(cfg, module.grid(cfg)) if line else None
