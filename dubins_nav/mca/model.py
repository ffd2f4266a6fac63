"""A problem's local model: what the one-step law (``mca.law``) needs at any state and control.

Every problem of the project is a product of blocks of axes, each with a drift law that the
problems own and pass in (this package imports none of them):

- ``problems.relative.relative_block_drift`` on (r, phi, alpha), two Dubins vehicles (9.11)-(9.13):
  speeds (v_self, v_other), variance rate ``var`` on alpha only;
- ``problems.planar.planar_block_drift`` on (r, phi), a vehicle and a point (5.6)-(5.7) / (8.6)-(8.9) /
  (10.18)-(10.21) / (11.13)-(11.16): speed v, noise intensity sigma (variance rates sigma^2 on r
  and sigma^2 / r^2 on phi).

A ``LocalModel`` holds the blocks, the ends of every axis, the running cost, the discount and
the controls; each problem's ``local_model(cfg)`` builds it from its config, and tests check that
the law evaluated from it is the chain the problem's solver builds (tests/test_law.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .chain import ABSORB, END_CODES, PERIODIC, BlockModel, Chain, End, build_chain


@dataclass(frozen=True)
class Block:
    """One block of axes ``start .. stop-1`` and its drift law: ``law(xs, u, block)`` gives the
    drifts and variance rates (two lists, one array per axis of the block) at the block's
    coordinate arrays ``xs`` for turn rates ``u``, numpy broadcasting.

    relative: ``v`` = v_self, ``v_other``, ``var`` the variance rate of alpha (rad^2/s);
    planar: ``v`` the speed, ``sigma`` the relative noise intensity. ``cost`` the block's running
    cost rate (per second of the chain); ``orbit`` = (d, L) replaces it by ((r - d) / L)^2 on
    the block's r (chapter 10's (10.16))."""

    law: Callable[..., tuple[list, list]]
    start: int
    stop: int
    v: float
    v_other: float = 0.0
    var: float = 0.0
    sigma: float = 0.0
    cost: float = 0.0
    orbit: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not callable(self.law):
            raise ValueError(f"a block's drift law is a function law(xs, u, block), not {self.law!r}")


@dataclass(frozen=True)
class LocalModel:
    """Blocks (covering the axes in order), the ends of every axis (None for a periodic one),
    the discount rate beta (1/s, 0 for none) and the controls (rad/s)."""

    blocks: tuple[Block, ...]
    ends: tuple[tuple[End, End] | None, ...]
    controls: tuple[float, ...]
    beta: float = 0.0

    @property
    def rank(self) -> int:
        return len(self.ends)

    def end_codes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(lo code, hi code, lo outside value, hi outside value) per axis, the codes of
        ``mca.chain`` (PERIODIC, REFLECT, ABSORB), as ``mca.chain.end_modes``."""
        d = self.rank
        lo, hi = np.full(d, PERIODIC, dtype=np.int64), np.full(d, PERIODIC, dtype=np.int64)
        lo_v, hi_v = np.zeros(d), np.zeros(d)
        for a, e in enumerate(self.ends):
            if e is not None:
                lo[a], hi[a] = END_CODES[e[0].kind], END_CODES[e[1].kind]
                lo_v[a], hi_v[a] = e[0].value, e[1].value
        return lo, hi, lo_v, hi_v

    @property
    def absorbing(self) -> bool:
        """Whether a move off some end leaves the grid (to an outside value)."""
        lo, hi, _, _ = self.end_codes()
        return bool(np.any(lo == ABSORB) or np.any(hi == ABSORB))

    def drift_at(self, x, u) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        """Drifts b_a and variance rates s_a (per axis) at states ``x`` (a tuple of d coordinate
        arrays) for turn rates ``u``, numpy broadcasting over both."""
        b, s = [], []
        for blk in self.blocks:
            b_blk, s_blk = blk.law(x[blk.start:blk.stop], u, blk)
            b += b_blk
            s += s_blk
        return tuple(b), tuple(s)

    def running_cost(self, x) -> np.ndarray:
        """The running cost rate at states ``x`` (tuple of d coordinate arrays), summed over blocks."""
        out = 0.0
        for blk in self.blocks:
            if blk.orbit is not None:
                d, unit = blk.orbit
                out = out + ((np.asarray(x[blk.start], dtype=float) - d) / unit) ** 2
            else:
                out = out + blk.cost
        return out


def chain_of(model: LocalModel, grid, terminal, terminal_value) -> Chain:
    """The chain of ``model`` on ``grid`` (``build_chain``), the one declaration of a problem's
    chain: each block's drifts and variance rates evaluated by its law on the block's own axes
    (a mesh of the block, never of the grid) for every control, its running cost, the model's
    ends and discount; ``terminal`` and ``terminal_value`` (broadcastable to the grid) the
    problem's sets."""
    u = np.asarray(model.controls, dtype=float)
    blocks = []
    for blk in model.blocks:
        axes = grid.axes[blk.start:blk.stop]
        xs = [x[None] for x in np.meshgrid(*[ax.coords() for ax in axes], indexing="ij")]
        drift, var = blk.law(xs, u.reshape((-1,) + (1,) * len(axes)), blk)
        if blk.orbit is not None:  # (10.16): ((r - d) / L)^2 on the block's r
            d, unit = blk.orbit
            cost = ((xs[0] - d) / unit) ** 2
        else:
            cost = blk.cost
        blocks.append(BlockModel(blk.start, blk.stop, tuple(drift), tuple(var), cost=cost))
    ends = {a: e for a, e in enumerate(model.ends) if e is not None}
    return build_chain(grid, blocks, u, terminal, terminal_value, ends=ends, beta=model.beta)
