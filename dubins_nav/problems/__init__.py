"""One module per one-on-one problem, listed once in ``PROBLEMS`` below; ``dubins-nav solve NAME``
is generated from that list. A problem module holds its schema, grid, sets, chain and solve, and
provides what ``Problem`` lists (checked when the registry first imports it):

- ``NAME``: its name, the one registered (tables store it; callers compare with it);
- ``CONFIG``: its frozen config dataclass, with ``problem: Literal["<name>"]``;
- ``grid(config) -> Grid``: cheap, no arrays;
- ``memory_bytes(config) -> int``: the peak memory of its solve, estimated before any grid-sized
  allocation;
- ``solve(config, progress) -> TableData``;
- ``table_contents(config) -> tables.Contents``: what its table holds, the attributes the config
  fixes and the values of each dataset (``tables.Table`` checks a table against it);
- optionally ``work(config, grid) -> estimate.Work``: what its solve does on a grid (the grid its sweeps run
  on, the controls, its groups of solves, a bound on their sweeps), for ``estimate.estimate``, the one
  estimate of cells, memory and time that ``solve --dry-run`` prints (and, for a problem with
  ``estimate``, the line before its solve);
- optionally ``refuse_unsolvable(config, grid)``: the refusals its solve makes before any sweep
  (``pipeline.Refused``: a target set with no node, values float64 cannot resolve), which the dry
  run makes too;
- optionally ``estimate(config, grid) -> str``: a line printed before the solve, before its memory
  check (``estimate_line``: the same estimate as the dry run's).

By convention (for controllers and tests, not needed by ``solve``) a problem with terminal sets
offers ``sets(config, grid)``, a frozen record of named boolean masks (e.g. ``InspectionSets``).
Adding a problem: its module here and one ``PROBLEMS.register`` line below; then a marker pair
in configs/README.md (``python -m dubins_nav.docs`` writes its key table) and a demo config.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

from ..registry import Registry


class NoSolution(RuntimeError):
    """A problem whose solve finds no admissible control (reported as one error line)."""


@dataclass(frozen=True)
class Problem:
    """A registered problem module's members, checked (see the module docstring)."""

    name: str
    help: str
    module: ModuleType
    NAME: str
    CONFIG: type
    grid: Callable
    memory_bytes: Callable
    solve: Callable
    table_contents: Callable
    work: Callable | None = None
    refuse_unsolvable: Callable | None = None
    estimate: Callable | None = None


PROBLEMS: Registry[Problem] = Registry("problem", Problem, __name__)
PROBLEMS.register("inspection", """Chapter 6/9 inspection: blue enters a red's tail sector in minimum expected time,
    avoiding the penalty set. Writes value, control, time, hazard (and the target/penalty masks).""")
PROBLEMS.register("tailchase", """Chapters 4/7 tail chase: groups `blue` (value, control, time, hazard, avoid) and
    `red` (value, control, time), with blue avoiding configurations from which red reaches its tail first
    (model.avoidance: none | once | iterate).""")
PROBLEMS.register("waypoint", """Chapters 5/8 waypoint: time to the disc r_w <= R_min. model.model = deterministic:
    the analytic feedback (5.15) simulated from every cell; wind: the stochastic problem (8.18). Writes value,
    control, time (and the target mask).""")
PROBLEMS.register("obstacle", """Chapters 5/8 obstacle: model.model = hazard: H of (5.24), absorbing at R_max; safe:
    time to the safe configuration (8.32) with M on collision. Writes value, control, time, hazard, probability
    (= hazard / M) and the masks.""")
PROBLEMS.register("navigation", """Chapter 11 waypoint and one Brownian obstacle on (r_w, phi_w, r_o, phi_o): value V
    (M on r_o <= d, 0 on r_w <= R_min), control, expected time T, hazard H = V - T and P = H/M. Prints the memory
    estimate first and refuses a grid that does not fit.""")
PROBLEMS.register("tracking", """Chapter 10 tracking: orbit a Brownian target at distance d, discounted
    (10.16)-(10.24). table = shadow: the 4-D (r_T, phi_T, r_o, phi_o) table with V = M on r_o <= D (prints its
    memory and time estimate first, refuses a grid that does not fit); orbit: (r_T, phi_T) alone, the
    circumnavigation baseline. Writes value and control.""")


def problem(name: str) -> Problem:
    """The checked record of problem ``name`` (imported on demand: keeps ``--help`` fast)."""
    return PROBLEMS.get(name)


def get(name: str) -> ModuleType:
    """The module of problem ``name``, checked, for its problem-specific members (sets, role, ...)."""
    return PROBLEMS.get(name).module


def config_class(name: str) -> type:
    """The config dataclass of problem ``name``."""
    return PROBLEMS.get(name).CONFIG


def check_memory(name: str, cfg) -> int:
    """Refuse (``GridTooLarge``) a solve of problem ``name`` whose ``memory_bytes`` estimate does not
    fit in the memory available, before anything grid-sized exists. Returns the estimate (bytes).
    On MPI ranks each rank checks its own (``rank_bytes``) against its share of its machine's
    memory (the ranks on one machine share it)."""
    from ..mca.chain import check_bytes
    from ..mca.ranks import world

    p, w = problem(name), world()
    fraction = getattr(cfg, "memory_fraction", 0.8)
    if not w.distributed:
        return check_bytes(p.memory_bytes(cfg), p.grid(cfg), fraction=fraction)
    from ..mca.chain import GridTooLarge

    try:
        need, refusal = check_bytes(rank_bytes(name, cfg, w.size), p.grid(cfg), f"on each of {w.size} ranks",
                                    fraction / w.node_ranks()), ""
    except GridTooLarge as exc:
        need, refusal = 0, str(exc)
    refusals = w.comm.allgather(refusal)  # every rank refuses if one must (its machine's memory)
    if any(refusals):
        rank = next(k for k, r in enumerate(refusals) if r)
        raise GridTooLarge(f"rank {rank}: {refusals[rank]}")
    return need


# the interpreter, numpy, numba and h5py of one process beside the arrays (peak RSS of a tiny
# solve: ~230 MB), in a process's or a rank's estimate
BASE_BYTES = 256 * 2**20


def rank_bytes(name: str, cfg, ranks: int) -> int:
    """Peak bytes of the largest of ``ranks`` MPI ranks' solve of problem ``name``
    (mca/ranks.py): a 4-D table's rank holds its slab of the grid (``ranks.largest_share`` of the
    cells, halo rows counted) of what one process would, beside its own interpreter; the smaller
    tables' results are joined whole on every rank, so each rank counts the whole solve."""
    from ..mca.ranks import largest_share

    p = problem(name)
    need, g = p.memory_bytes(cfg), p.grid(cfg)
    if ranks <= 1 or len(g.axes) < 4:
        return need
    return int(max(need - BASE_BYTES, 0) * largest_share(g, ranks)) + BASE_BYTES


def refuse(name: str, cfg) -> None:
    """The refusals the solve of problem ``name`` makes before any sweep, beyond the memory check
    (its ``refuse_unsolvable``: ``pipeline.Refused``, a NoSolution); nothing grid-sized."""
    p = problem(name)
    if p.refuse_unsolvable is not None:
        p.refuse_unsolvable(cfg, p.grid(cfg))


def preview(name: str, cfg) -> str | None:
    """The line a problem with ``estimate`` prints before its solve (cells, memory, time)."""
    p = problem(name)
    return p.estimate(cfg, p.grid(cfg)) if p.estimate else None
