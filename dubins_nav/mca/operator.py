"""A chain's Bellman operator in the compact forms the fast kernels sweep (relax.py).

``Operator.of(chain)`` folds the chain's ends and discount once and picks the form:
- *stencil* for chains of 1 to 3 axes (the blocks' rates summed per cell): per cell and
  control the neighbour weights W = g lam / (q - g lam_self), the constant C = (c + g s_abs) INV and
  INV = 1 / (q - g lam_self);
- *product* for 4-D chains of two blocks of two axes: the rates stay per block cell;
- *fixed*: one policy of a stencil chain, its line eliminations computed once (fixed.py), for
  evaluations.
The first two sweep lines along the last axis (relax.py).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numba
import numpy as np

from . import fixed, point, relax
from .chain import MIRROR, PERIODIC, Chain


# stencil sweeps of grids this large run in the tiles of the wavefront schedule (relax.schedule),
# in parallel where there are threads; smaller ones in one tile (the same result)
WAVEFRONT_CELLS = 20_000
# a fixed operator's two line passes run fused by slab (fixed.sweep_both) on up to this many
# threads: the fusion keeps two threads busy, the wavefront tiles as many as there are (measured
# on 2 only: fused 8.3 / 9.8 ms against 8.7 / 11.8 forward / backward, docs/engine.md)
FUSED_THREADS = 2


NO_MIRROR = np.zeros(2, dtype=np.bool_)


class UnsupportedChain(ValueError):
    """The chain's layout has no fast kernel (use ``solver.method: gauss-seidel``)."""


@dataclass(frozen=True, eq=False)
class Operator:
    """A chain ready for line sweeps; ``form`` is "stencil", "product" or "fixed"; ``data`` the
    arrays the kernels take after (V, policy, improve, terminal), for "fixed" (coef, shape,
    periodic) of ``fixed.fold`` and ``fixed.factor``, and ``lines`` each line axis's per-line
    arrays (``fixed.factors``)."""

    chain: Chain
    form: str
    data: tuple
    mirror: np.ndarray = field(default_factory=lambda: NO_MIRROR)  # (2,) bool: axis 1's mirror ends
    lines: dict = field(default_factory=dict, repr=False)
    _schedules: dict = field(default_factory=dict, repr=False)

    @classmethod
    def of(cls, chain: Chain, policy: np.ndarray | None = None) -> Operator:
        """The chain's operator over all its controls, or with ``policy`` (per cell control
        indices) on grids of up to 3 axes the "fixed" form of that one policy (fixed.py), for
        evaluations: a third of the weights to read on three controls and no division in the line
        solves (measured on the paper inspection grid's mirror half, 2 threads: 8.3-9.5 against
        17.9-22.1 ms a sweep). The product form keeps its per-block rates either way."""
        grid = chain.grid
        d = len(grid.axes)
        n_blocks = len(chain.block_div)
        terminal, shape4, strides4, periodic4, bst, boa, rates4, blocks4, beta, pad = chain.kernel_args
        ends = np.flatnonzero((chain.lo_mode == MIRROR) | (chain.hi_mode == MIRROR))
        if chain.mirrored and not (d in (3, 4) and chain.flips == (d - 1,) and list(ends) == [1]):
            raise UnsupportedChain("mirror ends need 3 axes, or 4 in two blocks of two, with the mirror "
                                   "on axis 1 and the last axis negated")
        mirror = np.array([chain.lo_mode[1] == MIRROR, chain.hi_mode[1] == MIRROR]) if d > 1 else NO_MIRROR
        if d <= 3:
            # per cell and control (all of them, or the policy's one), compiled (relax.stencil_fold,
            # the same bits as numpy's fancy indexing: the whole paper inspection grid's full
            # operator 0.075 s against 0.31 s, chapter 7's red role 0.14 s against 0.51 s); the
            # discount by numpy's exp, whose last bits the tables have always had
            pol = None if policy is None else np.ascontiguousarray(policy, dtype=np.int8).ravel()
            shape2 = (grid.size, rates4.shape[1] if policy is None else 1)
            div = np.ascontiguousarray(chain.block_div, dtype=np.int64)
            mod = np.ascontiguousarray(chain.block_mod, dtype=np.int64)
            g = None
            if beta > 0:
                q = np.empty(shape2)
                relax.total_rates(blocks4, div, mod, pol, q)
                with np.errstate(divide="ignore", over="ignore"):
                    g = np.exp(-beta / q)
            # padded in front to 3 axes (relax.py): a padded axis has one point and no moves
            W, C, INV = np.zeros(shape2 + (6,)), np.empty(shape2), np.empty(shape2)
            relax.stencil_fold(rates4, blocks4, div, mod, np.asarray(chain.block_of_axis, dtype=np.int64),
                               pad, pol, g, W, C, INV)
            shape3 = np.array((1,) * (3 - d) + grid.shape, dtype=np.int64)
            per3 = np.array([False] * (3 - d) + [ax.periodic for ax in grid.axes])
            if policy is not None:  # W and C hold the policy's control alone: index 0 everywhere
                return cls._fixed(chain, W, C, np.zeros(grid.size, dtype=np.int8), shape3, per3, mirror)
            data = (np.ascontiguousarray(W), np.ascontiguousarray(C), np.ascontiguousarray(INV),
                    shape3, per3)
            return cls(chain, "stencil", data, mirror)
        if d == 4 and n_blocks == 2 and list(chain.block_of_axis) == [0, 0, 1, 1]:
            k0, k1 = grid.shape[0] * grid.shape[1], grid.shape[2] * grid.shape[3]
            n_u = rates4.shape[1]
            # per control, block cells last (relax.py): a line's coefficients are contiguous
            def per_control(a):
                return np.ascontiguousarray(a.transpose(1, 2, 0))
            R0 = per_control(rates4[:k0, :, 0:2, :].reshape(k0, n_u, 4))
            R1 = per_control(rates4[:k1, :, 2:4, :].reshape(k1, n_u, 4))
            A0 = per_control(blocks4[:k0, :, 0, :])
            A1 = per_control(blocks4[:k1, :, 1, :])
            per = np.array([chain.lo_mode[a] == PERIODIC for a in range(4)])
            data = (R0, A0, R1, A1, float(beta), np.array(grid.shape, dtype=np.int64), per)
            return cls(chain, "product", data, mirror)
        raise UnsupportedChain(
            f"no fast kernel for a {d}-D chain in {n_blocks} blocks (the fast methods take 1 to 3 "
            "axes, or 4 axes in two blocks of two); use solver.method: gauss-seidel")

    @classmethod
    def _fixed(cls, chain: Chain, W, C, policy, shape3, per3, mirror) -> Operator:
        """The "fixed" operator of ``policy`` over the stencil arrays W (N, U, 6), C (N, U)."""
        n = chain.grid.size
        coef = np.zeros((n, fixed.columns(shape3, per3)))
        fixed.fold(W, C, np.ascontiguousarray(policy, dtype=np.int8).ravel(), chain.terminal.ravel(),
                   chain.terminal_value.ravel().astype(float), np.full(n, -1, dtype=np.int8), coef)
        op = cls(chain, "fixed", (coef, shape3, per3), mirror)
        if 0 in op.line_axes:
            raise UnsupportedChain("the fixed-policy kernel sweeps lines along the last two axes only")
        op._factor()
        return op

    def _factor(self) -> None:
        coef, shape, periodic = self.data
        for a in self.line_axes:
            self.lines[a] = fixed.factors(coef, shape, periodic, a)

    def follower(self):
        """For a stencil operator over all controls: the "fixed" operator of a policy and the
        function ``follow(policy)`` that makes it that policy's, copying only the cells whose
        control changed since its last call and eliminating its lines again if any did (the
        evaluations of policy iteration, the fixed-policy sweeps of modified policy iteration)."""
        W, C, INV, shape, periodic = self.data
        n = W.shape[0]
        one = Operator._fixed(self.chain, W, C, np.zeros(n, dtype=np.int8), shape, periodic, self.mirror)
        last = np.zeros(n, dtype=np.int8)
        coef = one.data[0]
        terminal, value = self.chain.terminal.ravel(), self.chain.terminal_value.ravel().astype(float)

        def follow(policy: np.ndarray) -> None:
            if fixed.fold(W, C, policy, terminal, value, last, coef):
                one._factor()

        return one, follow

    def take(self, V: np.ndarray, part) -> None:
        """A "fixed" operator's halo cells on MPI ranks (mca/ranks.py): it holds a terminal cell's
        value as its constant, and writes it back each sweep, so the values the neighbours sent
        (in flat ``V``) become the constants; nothing for other forms (they read V)."""
        if self.form != "fixed" or not part.distributed:
            return
        coef = self.data[0]
        for cells in part.halo:
            coef[cells, 6] = V[cells]

    @property
    def terminal(self) -> np.ndarray:
        return self.chain.kernel_args[0]

    def zebra_ok(self, order: str) -> bool:
        """Whether sweeps run in parallel slabs of the first axis (see mca.solve._use_zebra)."""
        grid = self.chain.grid
        # slabs of the first axis; a 1-D grid is a single line
        if order == "lexicographic" or len(grid.axes) < 2:
            return False
        n0 = grid.shape[0]
        ok = n0 >= 4 and not (grid.axes[0].periodic and n0 % 2)
        if order == "zebra":
            return ok
        if self.form != "product":
            # lexicographic: the wavefront schedule runs it in parallel (relax.schedule), and on
            # slow mixing it needs about half zebra's sweeps (the paper inspection value on its
            # mirror half: 404 against 696)
            return False
        # a slab must hold enough work to pay for the threads (measured on the 201 x 144 obstacle
        # table, 144 cells a slab: 2 threads took 30 ms a sweep against 1.8 ms on one)
        return ok and grid.size >= 20_000 and grid.size // n0 >= 2_000 and numba.get_num_threads() > 1

    @functools.cached_property  # every sweep asks
    def line_axes(self) -> tuple[int, ...]:
        """The axes (of the padded kernel grid) whose lines one sweep visits, the last (noise)
        axis first: the periodic axes of the stencil form, where turning and circling couple the
        cells most (measured on the chapter 7 red role, 50x36x36: value + time in 987 + 275 line
        sweeps over alpha and phi, 1499 + 373 over alpha alone, 803 + 225 adding r lines, whose
        strided lines cost more than they save; 2784 + 1827 point sweeps); on grids of up to two
        axes every axis; the last axis of the product form."""
        if self.form == "product":
            return (3,)
        shape, periodic = self.data[-2], self.data[-1]
        if shape[0] == 1:  # up to 2 axes: lines along r too (chapter 5's hazard: 125 sweeps, not 502)
            return tuple(a for a in (2, 1) if shape[a] > 2) or (2,)
        # a mirror-halved axis 1 is an angle as well, its lines ending at the mirrors
        axes = tuple(a for a in (2, 1, 0) if (periodic[a] or (a == 1 and self.mirror.any())) and shape[a] > 2)
        return axes or (2,)

    def relax(self, V, policy, improve: bool, forward: bool, zebra: bool = False) -> float:
        """One sweep of the line method: lines along each of ``line_axes`` in turn; max |dV|. A
        "fixed" operator sweeps its own policy, with ``improve`` False. A fixed
        operator's alpha and phi lines run fused by slab where the order allows it (``fixed.sweep_both``:
        the same values, each slab's coefficients read from memory once a sweep, not twice)."""
        periodic = self.data[-1]
        if (self.form == "fixed" and self.line_axes == (2, 1) and not zebra and not periodic[0]
                and numba.get_num_threads() <= FUSED_THREADS):
            return fixed.sweep_both(V, *self.data, self.mirror, *self.lines[2], *self.lines[1], forward)
        return max(self.sweep(V, policy, improve, forward, True, zebra, a) for a in self.line_axes)

    def sweep(self, V, policy, improve: bool, forward: bool, exact: bool = True,
              zebra: bool = False, axis: int | None = None) -> float:
        """One line sweep in place (controls chosen when ``improve``), lines along ``axis``
        (default the last); returns max |dV|."""
        term = self.terminal
        if self.form == "fixed":
            if improve or not exact:
                raise ValueError("a fixed-policy operator sweeps its own policy exactly")
            axis = 2 if axis is None else axis
            return fixed.sweep(V, *self.data, self.mirror, axis, *self.lines[axis],
                               *self._schedule(axis, zebra), forward)
        if self.form == "stencil":
            axis = 2 if axis is None else axis
            return relax.sweep_stencil(V, policy, improve, term, *self.data, self.mirror, axis,
                                       *self._schedule(axis, zebra), forward, exact)
        kernel = relax.sweep_product_zebra if zebra else relax.sweep_product
        return kernel(V, policy, improve, term, *self.data, self.mirror, forward, exact)

    def point(self, V, policy, improve: bool, forward: bool, zebra: bool = False) -> float:
        """One point Gauss-Seidel sweep in place (``solver.method: point``), controls chosen when
        ``improve``; max |dV|. The stencil form by its own kernel (point.py), the product form by
        its line kernel's point pass."""
        if self.form == "stencil":
            return point.sweep(V, policy, improve, self.terminal, *self.data, self.mirror,
                               *self._schedule(2, zebra), forward)
        if self.form == "product":
            return self.sweep(V, policy, improve, forward, False, zebra)
        raise ValueError("a fixed-policy operator sweeps its lines exactly (relax)")

    def _schedule(self, axis: int, zebra: bool) -> tuple[np.ndarray, np.ndarray]:
        """The tiles and phases (relax.schedule) of a stencil sweep along ``axis``: zebra where asked
        and the slabs allow it, else the lexicographic order, in wavefront tiles on large grids."""
        shape, periodic = self.data[-2], self.data[-1]
        slab = (0 if axis != 0 else 1) if shape[0 if axis != 0 else 1] > 1 else (2 if axis != 2 else 1)
        zebra = zebra and shape[slab] >= 4 and not (periodic[slab] and shape[slab] % 2)
        order = ("zebra" if zebra else "wavefront" if self.chain.grid.size >= WAVEFRONT_CELLS and shape[0] > 1
                 else "serial")
        key = (axis, order, numba.get_num_threads())
        if key not in self._schedules:
            self._schedules[key] = relax.schedule(shape, axis, order, key[2])
        return self._schedules[key]
