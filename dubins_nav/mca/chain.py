"""The locally consistent Markov chain of a problem: rates per block of axes, ends, terminal sets.

A problem describes its controlled diffusion by per-axis drift ``b_a(x, u)`` and diffusion variance
rate ``s_a(x)``. When each axis's drift depends only on its own block of axes (docs/model.md#product-structure),
rates are stored per block cell and per control, never per full-grid cell:

    lam_a+ = max(b_a, 0)/h_a + s_a/(2 h_a^2)      lam_a- = max(-b_a, 0)/h_a + s_a/(2 h_a^2)
    Q = sum_a (lam_a+ + lam_a-),   dt = 1/Q,   p(x -> x +- h_a e_a) = lam_a+- dt

Blocks are contiguous runs of axes, so a block's cell index is ``(flat // div) % mod``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit, prange

from ..grid import Grid
from .ranks import WHOLE, Part

PERIODIC, REFLECT, ABSORB, MIRROR = 0, 1, 2, 3
END_CODES = {"reflect": REFLECT, "absorb": ABSORB, "mirror": MIRROR}


class GridTooLarge(RuntimeError):
    """Raised before allocating a chain that would not fit in the memory available."""


@dataclass(frozen=True)
class BlockModel:
    """Drift and diffusion of one contiguous block of axes ``start .. stop-1``.

    ``drift[k]`` is the drift of axis ``start + k``, shape ``(U, *block_shape)``;
    ``diffusion[k]`` its variance rate, broadcastable to that shape;
    ``cost`` the running cost contributed by this block, broadcastable to ``(U, *block_shape)``.
    """

    start: int
    stop: int
    drift: tuple[np.ndarray, ...]
    diffusion: tuple[np.ndarray, ...]
    cost: np.ndarray | float = 0.0


@dataclass(frozen=True)
class End:
    """What happens to a move off a non-periodic axis end: stay (reflect), leave to ``value``
    (absorb), or land on the mirror image of the cell it would reach (mirror: the grid is half of a
    symmetric problem, the move's target reflected back inside with ``Chain.flips`` negated;
    mca/mirror.py)."""

    kind: str = "reflect"
    value: float = 0.0


@dataclass(frozen=True)
class Chain:
    """A controlled Markov chain on ``grid`` ready for the kernels.

    rates: (K, U, D, 2) float64, ``rates[k, u, a, 0]`` = lam_a- and ``[..., 1]`` = lam_a+ at block
    cell ``k`` of the block holding axis ``a``; cost: (K, U, B) running cost per block;
    terminal: grid-shaped bool; terminal_value: float64 of the grid's shape (used where terminal),
    usually a read-only broadcast view of a smaller array (``np.broadcast_to``: no bytes per cell);
    controls: (U,) control values; beta: discount rate (1/s), 0 for none; flips: the periodic
    axes whose index a move across a mirror end negates (``k -> -k mod n``, mca/mirror.py).
    """

    grid: Grid
    controls: np.ndarray
    rates: np.ndarray
    cost: np.ndarray
    block_of_axis: np.ndarray
    block_div: np.ndarray
    block_mod: np.ndarray
    lo_mode: np.ndarray
    hi_mode: np.ndarray
    lo_value: np.ndarray
    hi_value: np.ndarray
    terminal: np.ndarray
    terminal_value: np.ndarray
    beta: float = 0.0
    flips: tuple[int, ...] = ()
    # the rank's slab where the solve runs on MPI ranks (mca/ranks.py): the grid is its local grid,
    # its halo rows terminal; the bounds below are reduced over the ranks
    part: Part = WHOLE

    @property
    def mirrored(self) -> bool:
        """Whether an axis end is a mirror (the chain is half of a symmetric problem)."""
        return bool(np.any(self.lo_mode == MIRROR) or np.any(self.hi_mode == MIRROR))

    @property
    def block_stride(self) -> np.ndarray:
        """Per axis, its stride inside its own block's flat index."""
        shape, boa = self.grid.shape, self.block_of_axis
        out = np.ones(len(shape), dtype=np.int64)
        for a in range(len(shape) - 2, -1, -1):
            if boa[a + 1] == boa[a]:
                out[a] = out[a + 1] * shape[a + 1]
        return out

    def end_values(self) -> tuple[float, float]:
        """(least, largest) value the chain can end in: its terminal cells' values and its
        absorbing ends' outside values; (0, 0) when it has neither."""
        ends = []
        terminal = self.part.owned(self.terminal)  # a halo row's values are its owner's to count
        if terminal.any():
            tv = self.part.owned(self.terminal_value)[terminal]
            ends += [float(tv.min()), float(tv.max())]
        for a in range(len(self.grid.axes)):
            for mode, value in ((self.lo_mode[a], self.lo_value[a]), (self.hi_mode[a], self.hi_value[a])):
                if mode == ABSORB:
                    ends.append(float(value))
        part = self.part
        if not part.distributed:
            return (min(ends), max(ends)) if ends else (0.0, 0.0)
        lo, hi = part.min(min(ends, default=math.inf)), part.max(max(ends, default=-math.inf))
        return (lo, hi) if math.isfinite(lo) else (0.0, 0.0)

    @cached_property
    def value_floor(self) -> float:
        """A lower bound of every policy's values: with no negative running cost, no value is below
        the least value the chain can end in, or 0 (a path that never ends costs at least 0);
        -inf where some running cost is negative."""
        if self.part.min(float(self.cost.min()) if self.cost.size else 0.0) < 0.0:
            return -np.inf
        return min(0.0, self.end_values()[0])

    @cached_property
    def value_ceiling(self) -> float:
        """An upper bound of the optimal values (of every policy's): with no running cost the
        largest end value; discounted (beta > 0) the larger of that and c_max dt / (1 - exp(-beta
        dt)), the fixed point of V_max = c_max dt + exp(-beta dt) V_max, at the longest step dt =
        1 / (the sum over blocks of each block's least total rate), the bound growing with dt;
        inf for an undiscounted chain with running cost (time has no bound from the chain alone)."""
        top = self.end_values()[1]
        blocks = range(len(self.block_mod))
        c_max = self.part.max(sum(max(float(self.cost[:int(self.block_mod[b]), :, b].max()), 0.0) for b in blocks))
        if c_max == 0.0:
            return top
        if self.beta <= 0.0:
            return math.inf
        q_min = sum(float(self.rates[:int(self.block_mod[b])][:, :, self.block_of_axis == b, :].sum(axis=(2, 3)).min())
                    for b in blocks)
        q_min = self.part.min(q_min)
        if q_min <= 0.0:  # a cell that never moves: its value c / (1 - exp(-beta dt)) has no bound
            return math.inf
        dt = 1.0 / q_min
        return max(top, c_max * dt / -math.expm1(-self.beta * dt))

    @cached_property
    def kernel_args(self) -> tuple:
        """The arguments the sweep kernels take after (V, policy, improve), padded to 4 axes.

        Per block cell and control, ``blocks[k, u, b]`` = (total rate q, reflected (self) rate,
        sum of absorbed rate * outside value, running cost); in-grid rates per axis with the moves
        off a reflecting or absorbing end zeroed. Those ends are folded here so the kernel has no
        end logic; a mirror end's moves stay, for the kernel to read from the mirror image.
        """
        shape, d = self.grid.shape, len(self.grid.axes)
        pad = 4 - d
        k_max, n_u = self.rates.shape[:2]
        rates = np.zeros((k_max, n_u, 4, 2))
        blocks = np.zeros((k_max, n_u, 2, 4))
        bstride = self.block_stride
        _fold_ends(np.ascontiguousarray(self.rates, dtype=np.float64),
                   np.ascontiguousarray(self.cost, dtype=np.float64),
                   np.asarray(self.block_of_axis, dtype=np.int64), np.asarray(bstride, dtype=np.int64),
                   np.array(shape, dtype=np.int64), np.array([ax.periodic for ax in self.grid.axes]),
                   np.asarray(self.lo_mode, dtype=np.int64), np.asarray(self.hi_mode, dtype=np.int64),
                   np.asarray(self.lo_value, dtype=np.float64), np.asarray(self.hi_value, dtype=np.float64),
                   pad, rates, blocks)
        shape4 = np.array((1,) * pad + shape, dtype=np.int64)
        strides4 = np.array([int(np.prod(shape4[a + 1:])) for a in range(4)], dtype=np.int64)
        periodic = np.array([False] * pad + [ax.periodic for ax in self.grid.axes])
        boa = np.concatenate([np.zeros(pad, dtype=np.int64), self.block_of_axis])
        bst = np.concatenate([np.zeros(pad, dtype=np.int64), bstride])
        return (self.terminal.ravel(), shape4, strides4, periodic, bst, boa, rates, blocks,
                self.beta, pad)

    def time_chain(self) -> Chain:
        """The same chain with running cost 1 s, value 0 on every terminal cell and no discount:
        its policy evaluation is the expected time to the terminal set (backward Kolmogorov)."""
        cost = np.zeros_like(self.cost)
        cost[:, :, 0] = 1.0
        zeros = np.zeros(len(self.grid.axes))
        chain = dataclasses.replace(self, cost=cost, beta=0.0, terminal_value=np.broadcast_to(0.0, self.grid.shape),
                                    lo_value=zeros, hi_value=zeros)
        if "kernel_args" in self.__dict__:
            # the same moves: the folded rates carry over (shared, 64 bytes a block cell and control),
            # and of the per-block constants only the outside values (all 0) and the cost change
            args = self.kernel_args
            blocks = args[7].copy()
            blocks[:, :, :, 2] = 0.0
            blocks[:, :, :, 3] = 0.0
            blocks[:, :, :cost.shape[2], 3] = cost
            chain.__dict__["kernel_args"] = args[:7] + (blocks, 0.0, args[9])
        return chain


@njit(cache=True, parallel=True)
def _fold_ends(lam, cost, block_of_axis, bstride, n, periodic, lo_mode, hi_mode, lo_value, hi_value, pad,
               rates, blocks):
    """``Chain.kernel_args``' fold, per block cell k and control u, in place into ``rates`` (K, U,
    4, 2) and ``blocks`` (K, U, 2, 4), both zero: blocks[k, u, b] = (the total rate, the rates off
    reflecting ends, the rates off absorbing ends times their outside values, the running cost);
    the in-grid rates of axis a at rates[k, u, pad + a] with the moves off a reflecting or
    absorbing end zeroed (a mirror end's kept). The sums run in numpy's order (axes in turn, the
    lower end before the upper), so the folded arrays are the same bit for bit. lam (K, U, d, 2):
    the chain's rates; cost (K, U, blocks); n, periodic, modes and values per axis."""
    d = lam.shape[2]
    for k in prange(lam.shape[0]):
        for u in range(lam.shape[1]):
            for b in range(cost.shape[2]):
                blocks[k, u, b, 3] = cost[k, u, b]
            for a in range(d):
                b = block_of_axis[a]
                lo, hi = lam[k, u, a, 0], lam[k, u, a, 1]
                blocks[k, u, b, 0] += lo + hi
                if not periodic[a]:
                    ja = (k // bstride[a]) % n[a]
                    if ja == 0 and lo_mode[a] != MIRROR:
                        if lo_mode[a] == REFLECT:
                            blocks[k, u, b, 1] += lo
                        else:
                            blocks[k, u, b, 2] += lo * lo_value[a]
                        lo = 0.0
                    if ja == n[a] - 1 and hi_mode[a] != MIRROR:
                        if hi_mode[a] == REFLECT:
                            blocks[k, u, b, 1] += hi
                        else:
                            blocks[k, u, b, 2] += hi * hi_value[a]
                        hi = 0.0
                rates[k, u, pad + a, 0] = lo
                rates[k, u, pad + a, 1] = hi


def rates_from_drift(b: np.ndarray, s: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Upwind rates (lam-, lam+) for drift ``b`` and variance rate ``s`` on an axis of step ``h``."""
    diff = np.asarray(s, dtype=float) / (2.0 * h * h)
    return np.maximum(-b, 0.0) / h + diff, np.maximum(b, 0.0) / h + diff


def chain_bytes(grid: Grid, block_cells: list[int], n_controls: int, solver=None) -> int:
    """Bytes a chain and one solve need at their peak: the drift arrays a problem builds, the
    rates (raw and folded for the kernels), V, T, policy, masks, the table written and, by the
    ``solver`` settings (a SolverConfig; none: neither), with ``solver.policy_sweeps`` or policy
    iteration the one-policy operator of grids of up to 3 axes, and with ``solver.krylov`` (method
    line) the BiCGSTAB vectors of the evaluations."""
    from . import krylov
    from .fixed import FIXED_BYTES

    policy_sweeps = solver.policy_sweeps if solver is not None else 0
    d, n = len(grid.axes), grid.size
    k = max(block_cells)
    per_block_cell = n_controls * 8 * (3 * d + 8 + 8 + len(block_cells))
    per_cell = 8 * 6 + 4 * 6 + 2  # V, T, terminal value, meshes, outputs (float32), masks
    pi = solver is not None and krylov.in_value_solves(solver.policy_iteration, solver.krylov, solver.method)
    # the fixed operator that evaluations and modified policy iteration sweep (Operator.follower)
    follower = FIXED_BYTES * n if (policy_sweeps or pi) and d <= 3 else 0
    bicgstab = (krylov.workspace_bytes(n) if solver is not None
                and krylov.in_use(solver.krylov, solver.method) else 0)
    fallback = krylov.PI_COPY_BYTES * n if pi else 0
    return k * per_block_cell + n * per_cell + follower + bicgstab + fallback


# a cgroup "limit" at or above this is no limit (v1 writes 2^63 rounded down to a page)
NO_LIMIT = 2**60


def _read_int(path: str) -> int | None:
    """The integer in a one-line kernel file, or None (absent, unreadable, ``max``)."""
    try:
        with open(path) as fh:
            text = fh.read().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _proc_kib(path: str, key: str) -> int | None:
    """The ``key:`` line of a /proc file in kB, as bytes; None where the file or the line is not
    there (off Linux)."""
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def meminfo_available() -> int | None:
    """MemAvailable of /proc/meminfo (bytes): what the system can give without swapping; None
    off Linux."""
    return _proc_kib("/proc/meminfo", "MemAvailable")


def address_space_left() -> int | None:
    """Bytes this process may still map under its address-space limit (``ulimit -v``,
    RLIMIT_AS soft limit) beyond what it maps now (VmSize of /proc/self/status); None when
    unlimited. Every allocation counts against it, touched or not."""
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY or soft < 0:
        return None
    return max(soft - (_proc_kib("/proc/self/status", "VmSize") or 0), 0)


def cgroup_left() -> int | None:
    """Bytes the process's memory cgroup may still charge: cgroup v2 ``memory.max`` minus
    ``memory.current``, else v1 ``memory.limit_in_bytes`` minus ``memory.usage_in_bytes`` (the
    namespace's root under /sys/fs/cgroup, as a container sees its own group); None when
    neither sets a limit."""
    for limit_file, usage_file in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                                   ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                                    "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        limit = _read_int(limit_file)
        if limit is not None and limit < NO_LIMIT:
            return max(limit - (_read_int(usage_file) or 0), 0)
    return None


def memory_limits() -> dict[str, int]:
    """The limits on what this process may still allocate (bytes), by the name a message gives
    them: ``MemAvailable``, ``the address-space limit (ulimit -v)``, ``the cgroup limit``; only
    those that apply. Reading them takes well under a millisecond."""
    found = {"MemAvailable": meminfo_available(), "the address-space limit (ulimit -v)": address_space_left(),
             "the cgroup limit": cgroup_left()}
    return {name: value for name, value in found.items() if value is not None}


def _least_limit() -> tuple[str, int]:
    """(name, bytes) of the smallest of ``memory_limits``, or ("memory", half the physical memory)
    where none can be read."""
    limits = memory_limits()
    if limits:
        name = min(limits, key=limits.get)
        return name, limits[name]
    return "memory", os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2


def available_bytes() -> int:
    """Memory this process may still allocate now: the smallest of ``memory_limits`` (bytes), or
    half the physical memory where none can be read."""
    return _least_limit()[1]


def check_chain_memory(grid: Grid, block_cells: list[int], n_controls: int, fraction: float = 0.8) -> int:
    """Refuse (GridTooLarge) a chain that needs more than ``fraction`` of available memory."""
    return check_bytes(chain_bytes(grid, block_cells, n_controls), grid, f"{n_controls} controls", fraction)


def check_bytes(need: int, grid: Grid, what: str = "", fraction: float = 0.8) -> int:
    """Refuse (GridTooLarge) ``need`` bytes for work on ``grid`` beyond ``fraction`` of the memory
    available; ``what`` adds to the message (e.g. the number of controls). Returns ``need``."""
    limit, have = _least_limit()
    if need > fraction * have:
        extra = f", {what}" if what else ""
        raise GridTooLarge(
            f"grid {'x'.join(map(str, grid.shape))} ({grid.size:,} cells{extra}) needs "
            f"about {need / 2**30:.3g} GiB, but only {have / 2**30:.2f} GiB is available "
            f"({limit}, of which {fraction:g} may be used); "
            "use fewer points (--set grid.<axis>.points=...)")
    return need


def build_chain(grid: Grid, blocks: list[BlockModel], controls, terminal: np.ndarray,
                terminal_value: np.ndarray | float, ends: dict[int, tuple[End, End]] | None = None,
                beta: float = 0.0) -> Chain:
    """Assemble a Chain from per-block drift/diffusion (see BlockModel) and terminal sets.

    ``ends`` maps a non-periodic axis index to its (lower, upper) End; default reflect both.
    """
    controls = np.asarray(controls, dtype=float)
    d, n_u = len(grid.axes), len(controls)
    shape = grid.shape
    blocks = sorted(blocks, key=lambda blk: blk.start)
    if [b.start for b in blocks] != [0] + [b.stop for b in blocks[:-1]] or blocks[-1].stop != d:
        raise ValueError("blocks must be contiguous runs of axes covering all axes")
    if d > 4 or len(blocks) > 2:
        raise ValueError("the kernels handle up to 4 axes in up to 2 blocks")
    block_cells = [int(np.prod(shape[b.start:b.stop])) for b in blocks]
    # what this builds: the rates and costs per block cell and control, the terminal mask per cell
    # (the problem's own memory check, before its drift arrays, counts its solve: chain_bytes or
    # workspace.product_solve_bytes)
    check_bytes(max(block_cells) * n_u * (d * 2 + len(blocks)) * 8 + grid.size, grid, f"{n_u} controls")
    k_max = max(block_cells)
    rates = np.zeros((k_max, n_u, d, 2))
    cost = np.zeros((k_max, n_u, len(blocks)))
    block_of_axis = np.zeros(d, dtype=np.int64)
    block_div = np.zeros(len(blocks), dtype=np.int64)
    block_mod = np.zeros(len(blocks), dtype=np.int64)
    for ib, blk in enumerate(blocks):
        bshape = (n_u,) + shape[blk.start:blk.stop]
        kb = block_cells[ib]
        block_div[ib] = int(np.prod(shape[blk.stop:], dtype=np.int64))
        block_mod[ib] = kb
        for k, a in enumerate(range(blk.start, blk.stop)):
            block_of_axis[a] = ib
            b = np.broadcast_to(np.asarray(blk.drift[k], dtype=float), bshape)
            s = np.broadcast_to(np.asarray(blk.diffusion[k], dtype=float), bshape)
            lam_m, lam_p = rates_from_drift(b, s, grid.axes[a].step)
            rates[:kb, :, a, 0] = lam_m.reshape(n_u, kb).T
            rates[:kb, :, a, 1] = lam_p.reshape(n_u, kb).T
        c = np.broadcast_to(np.asarray(blk.cost, dtype=float), bshape)
        cost[:kb, :, ib] = c.reshape(n_u, kb).T
    if not np.all(np.isfinite(rates)) or rates.min() < 0:
        raise ValueError("rates must be finite and non-negative (check drift at the grid's ends)")
    lo_mode, hi_mode, lo_value, hi_value = end_modes(grid, ends)
    terminal = np.ascontiguousarray(np.broadcast_to(terminal, shape), dtype=bool)
    # a read-only view of what the problem gave (its sets are products of 1-D masks): no copy per cell
    tv = np.broadcast_to(np.asarray(terminal_value, dtype=float), shape)
    return Chain(grid, controls, rates, cost, block_of_axis, block_div, block_mod, lo_mode, hi_mode,
                 lo_value, hi_value, terminal, tv, float(beta))


def neighbour_targets(grid: Grid, idx: tuple[np.ndarray, ...], lo_mode, hi_mode,
                      flips: tuple[int, ...] = ()) -> np.ndarray:
    """Flat indices of the 2D neighbours of cells ``idx`` (a tuple of D index arrays of one shape).

    Returns shape ``idx[0].shape + (2D,)``: move 2a is axis a downwards, 2a+1 upwards; periodic axes
    wrap; a move off a reflecting end targets the cell itself; off an absorbing end it targets
    ``-1 - (2a + side)`` (that end's outside value); off a mirror end, the mirror image of the cell
    beyond it: index 1 (lower end) or n - 2 (upper) along the axis, every axis of ``flips`` negated.
    """
    shape, d = grid.shape, len(grid.axes)
    idx = tuple(np.asarray(i, dtype=np.int64) for i in idx)
    flat = np.ravel_multi_index(idx, shape)
    targets = np.empty(flat.shape + (2 * d,), dtype=np.int64)
    for a, ax in enumerate(grid.axes):
        for side, sign in ((0, -1), (1, +1)):
            j = idx[a] + sign
            moved = list(idx)
            moved[a] = np.mod(j, ax.n)
            tgt = np.ravel_multi_index(tuple(moved), shape)
            if not ax.periodic:
                mode = lo_mode[a] if side == 0 else hi_mode[a]
                inside = (j >= 0) & (j < ax.n)
                if mode == MIRROR:
                    image = list(moved)
                    image[a] = np.full_like(j, 1 if side == 0 else ax.n - 2)
                    for k in flips:
                        image[k] = np.mod(-idx[k], grid.axes[k].n)
                    outside = np.ravel_multi_index(tuple(np.broadcast_arrays(*image)), shape)
                else:
                    outside = flat if mode == REFLECT else -1 - (2 * a + side)
                tgt = np.where(inside, tgt, outside)
            targets[..., 2 * a + side] = tgt
    return targets


def end_modes(grid: Grid, ends: dict[int, tuple[End, End]] | None = None):
    """(lo_mode, hi_mode, lo_value, hi_value) per axis: PERIODIC, or the given End (default reflect)."""
    d = len(grid.axes)
    lo_mode = np.full(d, REFLECT, dtype=np.int64)
    hi_mode = np.full(d, REFLECT, dtype=np.int64)
    lo_value, hi_value = np.zeros(d), np.zeros(d)
    for a, ax in enumerate(grid.axes):
        if ax.periodic:
            lo_mode[a] = hi_mode[a] = PERIODIC
            continue
        lo, hi = (ends or {}).get(a, (End(), End()))
        lo_mode[a], hi_mode[a] = END_CODES[lo.kind], END_CODES[hi.kind]
        lo_value[a], hi_value[a] = lo.value, hi.value
    return lo_mode, hi_mode, lo_value, hi_value


def chain_law(chain: Chain, policy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The one-step law of every cell under a fixed policy, straight from the rates (no folding).

    Returns (targets (N, 2D) int64, probs (N, 2D), dt (N,)), targets as ``neighbour_targets``.
    For Monte Carlo of the chain and tests: an implementation independent of the sweep kernels.
    """
    grid = chain.grid
    shape, d, n = grid.shape, len(grid.axes), grid.size
    flat = np.arange(n)
    idx = np.unravel_index(flat, shape)
    pol = np.asarray(policy, dtype=np.int64).ravel()
    lams = np.empty((n, 2 * d))
    for a in range(d):
        ib = chain.block_of_axis[a]
        k = (flat // chain.block_div[ib]) % chain.block_mod[ib]
        for side in (0, 1):
            lams[:, 2 * a + side] = chain.rates[k, pol, a, side]
    targets = neighbour_targets(grid, idx, chain.lo_mode, chain.hi_mode, chain.flips)
    q = lams.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return targets, lams / q[:, None], 1.0 / q


def local_law(grid: Grid, idx: tuple[np.ndarray, ...], drift, diffusion, lo_mode, hi_mode):
    """The chain's one-step law at cells ``idx`` for drifts that need not be on the table's
    control set (the look-ahead controllers' candidates), by the same upwind rates as the chain.

    ``drift[a]`` and ``diffusion[a]`` broadcast to a common shape ``S`` whose trailing dims are
    ``idx[0].shape`` (e.g. (U, N)). Returns (targets idx-shape + (2D,), probs S + (2D,), dt S).
    """
    d = len(grid.axes)
    shape = np.broadcast_shapes(*(np.shape(b) for b in drift), *(np.shape(s) for s in diffusion),
                                np.shape(idx[0]))
    lams = np.empty(shape + (2 * d,))
    for a, ax in enumerate(grid.axes):
        lam_m, lam_p = rates_from_drift(np.asarray(drift[a], dtype=float), diffusion[a], ax.step)
        lams[..., 2 * a] = lam_m
        lams[..., 2 * a + 1] = lam_p
    q = lams.sum(axis=-1)
    return neighbour_targets(grid, idx, lo_mode, hi_mode), lams / q[..., None], 1.0 / q
