"""The processes a solve runs on: MPI ranks, each holding a slab of axis-0 rows of the grid.

Under ``mpiexec -n P`` (mpi4py), every rank runs the same solve on its own slab: the rows of axis 0
whose coordinates fall in its range, cut from the finest grid so that each coarser level's slab
covers the same stretch of the axis (the coarse-to-fine start resamples from the rank's own
coarse slab). Around it one halo row on each side that has a neighbour: a copy of the
neighbour's edge row, a terminal cell of the rank's chain (the kernels read it and never move
it), refreshed after every sweep (``Part.exchange``). Within a slab the sweeps are the
single-process kernels, unchanged; across slabs they are Jacobi, so the iterates differ from one
process's while the fixed point is the same chain's. Every number a stopping test, an error
estimate or a Krylov inner product needs is reduced over the ranks (``Part.max``, ``Part.dot``,
...), each cell counted once by its owner.

Axis 0 is never periodic on the project's grids (r, the first coordinate), the lines of the line
relaxation run along the last axis, and the mirror halves axis 1: a slab keeps all three whole.

Without MPI, or on one rank, every part is ``WHOLE``: the reductions are the identity and the
solve is the single-process solve, bit for bit.
"""

from __future__ import annotations

import math
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from ..grid import Axis, Grid

# environment variables an MPI launcher sets in every rank (MPICH/hydra and PMI-2 launchers, Open
# MPI, PMIx, Slurm's srun): mpi4py is imported (which initialises MPI) only where one is set, so a
# plain command never pays for it
LAUNCHED_BY = ("PMI_SIZE", "PMI_RANK", "OMPI_COMM_WORLD_SIZE", "PMIX_RANK")


class World:
    """The ranks of this run: ``comm`` the mpi4py communicator (None for one process)."""

    def __init__(self, comm=None):
        self.comm = comm
        self.rank = comm.Get_rank() if comm is not None else 0
        self.size = comm.Get_size() if comm is not None else 1
        self._node_ranks = 1
        if comm is not None:  # a collective: made here, where every rank makes its World
            from mpi4py import MPI

            local = comm.Split_type(MPI.COMM_TYPE_SHARED)
            self._node_ranks = local.Get_size()
            local.Free()

    @property
    def distributed(self) -> bool:
        return self.size > 1

    def node_ranks(self) -> int:
        """The ranks on this rank's machine (they share its memory)."""
        return self._node_ranks

    def max(self, x: float) -> float:
        """The largest ``x`` over the ranks; nan when any rank's is nan."""
        if not self.distributed:
            return x
        from mpi4py import MPI

        buf = np.array([-math.inf if x != x else x, 1.0 if x != x else 0.0])
        self.comm.Allreduce(MPI.IN_PLACE, buf, op=MPI.MAX)
        return math.nan if buf[1] else float(buf[0])

    def min(self, x: float) -> float:
        """The least ``x`` over the ranks; nan when any rank's is nan."""
        return -self.max(-x)

    def sum(self, x: float) -> float:
        """The sum of ``x`` over the ranks (in rank order: the same on every rank)."""
        if not self.distributed:
            return x
        from mpi4py import MPI

        buf = np.array([float(x)])
        self.comm.Allreduce(MPI.IN_PLACE, buf, op=MPI.SUM)
        return float(buf[0])

    def all(self, flag: bool) -> bool:
        """Whether ``flag`` holds on every rank."""
        return self.min(1.0 if flag else 0.0) > 0.5

    def gather_root(self, a: np.ndarray) -> np.ndarray | None:
        """The ranks' 1-D arrays joined in rank order on rank 0 (None elsewhere)."""
        if not self.distributed:
            return a
        parts = self.comm.gather(np.ascontiguousarray(a), root=0)
        return None if parts is None else np.concatenate(parts)

    def bcast(self, obj):
        """Rank 0's ``obj`` on every rank."""
        return obj if not self.distributed else self.comm.bcast(obj, root=0)


ONE = World()
_world: World | None = None
# environment variables a launcher sets to the number of processes it started
LAUNCHED_SIZE = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE")


def world() -> World:
    """This process's ranks: MPI's world where an MPI launcher started more than one process
    (mpi4py), else ``ONE``."""
    global _world
    if _world is None:
        _world = ONE
        if any(os.environ.get(k) for k in LAUNCHED_BY):
            try:
                from mpi4py import MPI
            except ImportError:
                pass  # ``without_mpi`` tells the command
            else:
                if MPI.COMM_WORLD.Get_size() > 1:
                    _world = World(MPI.COMM_WORLD)
    return _world


def without_mpi() -> int:
    """The processes an MPI launcher started where this one cannot join them (no mpi4py), else 0:
    each would solve the whole table alone."""
    if world().distributed:
        return 0
    sizes = [os.environ.get(k, "") for k in LAUNCHED_SIZE]
    size = max((int(v) for v in sizes if v.isdigit()), default=0)
    return size if size > 1 else 0


@contextmanager
def alone():
    """This process solves by itself inside the block, whatever launched it (the dry run's timing
    solves, which rank 0 alone runs)."""
    global _world
    before = world()
    _world = ONE
    try:
        yield
    finally:
        _world = before


@dataclass(frozen=True, eq=False)
class Part:
    """This rank's slab of ``grid``: its own rows ``lo:hi`` of axis 0, and ``below`` / ``above``
    halo rows (0 or 1: 1 where a neighbouring rank holds the rows beyond). The rank's arrays are
    over ``local`` (the own rows and the halos); ``own`` is the flat range of its own cells.
    ``WHOLE`` (no grid): one process holding everything."""

    world: World
    grid: Grid | None
    lo: int = 0
    hi: int = 0
    below: int = 0
    above: int = 0
    # halo exchanges made and the seconds they took (for the bench's per-sweep halo time)
    clock: list = field(default_factory=lambda: [0, 0.0])

    @property
    def distributed(self) -> bool:
        return self.world.distributed

    @property
    def local(self) -> Grid:
        """The grid of the rank's arrays: rows ``lo - below : hi + above`` of ``grid``."""
        ax = self.grid.axes[0]
        start = self.lo - self.below
        n = self.hi + self.above - start
        cut = Axis(ax.name, ax.lo + start * ax.step, ax.step, n, ax.periodic, ax.units)
        return Grid((cut,) + self.grid.axes[1:])

    @property
    def row(self) -> int:
        """Cells in one row of axis 0."""
        return math.prod(self.grid.shape[1:])

    @property
    def own(self) -> slice:
        """The flat range of the rank's own cells in its arrays (every cell for ``WHOLE``)."""
        if self.grid is None:
            return slice(None)
        return slice(self.below * self.row, (self.below + self.hi - self.lo) * self.row)

    @property
    def first_cell(self) -> int:
        """The whole grid's flat index of the rank's first array cell (its lower halo's)."""
        return 0 if self.grid is None else (self.lo - self.below) * self.row

    @property
    def halo(self) -> tuple[slice, ...]:
        """The flat ranges of the rank's halo cells in its arrays."""
        if self.grid is None:
            return ()
        n = (self.hi - self.lo + self.below + self.above) * self.row
        return ((slice(0, self.row),) if self.below else ()) + ((slice(n - self.row, n),) if self.above else ())

    def owned(self, a: np.ndarray) -> np.ndarray:
        """The own rows of a local grid-shaped array (a view; ``a`` itself for ``WHOLE``)."""
        if self.grid is None or not (self.below or self.above):
            return a
        return a[self.below:self.below + self.hi - self.lo]

    # ------------------------------------------------ reductions over the ranks' own cells

    def max(self, x: float) -> float:
        return self.world.max(x)

    def min(self, x: float) -> float:
        return self.world.min(x)

    def sum(self, x: float) -> float:
        return self.world.sum(x)

    def all(self, flag: bool) -> bool:
        return self.world.all(flag)

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """sum a*b over every rank's own cells (krylov.dot's fixed blocks on each)."""
        from .krylov import dot

        return self.sum(dot(a[self.own], b[self.own]))

    def absmax(self, a: np.ndarray) -> float:
        """max |a| over the ranks (halos hold copies of a neighbour's cells: they change nothing)."""
        from .krylov import absmax

        return self.max(absmax(a))

    def finite_range(self, a: np.ndarray) -> tuple[float, float]:
        """``krylov.finite_range`` over the ranks."""
        from .krylov import finite_range

        low, top = finite_range(a)
        return self.min(float(low)), self.max(float(top))

    def all_finite(self, a: np.ndarray) -> bool:
        """Whether every value of ``a`` on every rank is finite."""
        return self.all(bool(np.all(np.isfinite(a))))

    # ------------------------------------------------ halos

    def exchange(self, V: np.ndarray) -> None:
        """Refresh the halo rows of the flat local array ``V`` from the neighbours' edge rows (and
        send them this rank's), in place; non-blocking sends and receives, all four at once."""
        if not self.distributed or not (self.below or self.above):
            return
        from mpi4py import MPI

        t0 = time.perf_counter()
        comm, rank, row = self.world.comm, self.world.rank, self.row
        n = (self.hi - self.lo + self.below + self.above) * row
        requests = []
        if self.below:  # tag 1: a rank's last own row, up; tag 2: its first own row, down
            requests.append(comm.Irecv(V[0:row], source=rank - 1, tag=1))
            requests.append(comm.Isend(V[row:2 * row], dest=rank - 1, tag=2))
        if self.above:
            requests.append(comm.Irecv(V[n - row:n], source=rank + 1, tag=2))
            requests.append(comm.Isend(V[n - 2 * row:n - row], dest=rank + 1, tag=1))
        MPI.Request.Waitall(requests)
        self.clock[0] += 1
        self.clock[1] += time.perf_counter() - t0

    def gather_rows(self, a: np.ndarray) -> np.ndarray:
        """The whole grid's array from every rank's own rows ``a`` (own rows first axis), on every
        rank: for the results a problem reads whole (the 3-D tables)."""
        if not self.distributed:
            return a
        parts = self.world.comm.allgather(np.ascontiguousarray(a))
        return np.concatenate(parts, axis=0)


WHOLE = Part(ONE, None)


def _even_cut(n: int, ranks: int) -> list[int]:
    """The rows 0 = b_0 <= b_1 <= ... <= b_ranks = n that cut ``n`` rows evenly: rank k holds
    b_k .. b_{k+1} - 1."""
    return [round(k * n / ranks) for k in range(ranks + 1)]


def _first_row(ax: Axis, x: float) -> int:
    """The first row of ``ax`` at or above coordinate ``x`` (a row within 1e-9 of a step below
    counts as at it)."""
    return min(ax.n, max(0, math.ceil((x - ax.lo) / ax.step - 1e-9)))


@dataclass(frozen=True)
class Partition:
    """How a solve's grids are cut into the ranks' slabs: by coordinate along axis 0, at the rows
    that split ``finest``'s rows evenly, so every level of the coarse-to-fine ladder cuts the
    axis at the same places (each rank's coarse slab and its halo cover its finer rows)."""

    world: World
    cuts: tuple[float, ...] = ()  # the lowest coordinate of each rank's stretch after rank 0's

    @classmethod
    def of(cls, finest: Grid, world_: World | None = None) -> Partition:
        w = world() if world_ is None else world_
        if not w.distributed:
            return cls(w)
        ax = finest.axes[0]
        if ax.periodic:
            raise ValueError(f"grid.{ax.name}: a periodic first axis cannot be cut into slabs")
        return cls(w, tuple(float(ax.lo + b * ax.step) for b in _even_cut(ax.n, w.size)[1:-1]))

    def rows(self, grid: Grid, rank: int) -> tuple[int, int]:
        """Rows ``lo:hi`` of axis 0 of ``grid`` held by ``rank``."""
        ax = grid.axes[0]
        edges = [0] + [_first_row(ax, c) for c in self.cuts] + [ax.n]
        return edges[rank], edges[rank + 1]

    def fits(self, grid: Grid) -> bool:
        """Whether every rank holds at least two rows of ``grid`` (a slab and its halo rows apart)."""
        return all(hi - lo >= 2 for lo, hi in (self.rows(grid, k) for k in range(self.world.size)))

    def part(self, grid: Grid) -> Part:
        """This rank's ``Part`` of ``grid`` (``WHOLE`` on one process)."""
        if not self.world.distributed:
            return WHOLE
        rank = self.world.rank
        lo, hi = self.rows(grid, rank)
        return Part(self.world, grid, lo, hi, int(rank > 0), int(rank < self.world.size - 1))


def largest_share(grid: Grid, ranks: int) -> float:
    """The share of ``grid``'s cells the largest of ``ranks`` slabs holds, its halo rows counted
    (``Partition``'s even cut of axis 0): what a per-rank memory estimate scales by."""
    if ranks <= 1:
        return 1.0
    n = grid.axes[0].n
    bounds = _even_cut(n, ranks)
    rows = max(hi - lo + (k > 0) + (k < ranks - 1) for k, (lo, hi) in enumerate(zip(bounds, bounds[1:])))
    return min(1.0, rows / n)
