"""Monte Carlo of the Markov chain itself under a fixed policy (checks the tables)."""

from __future__ import annotations

import numpy as np
from numba import njit

from .chain import Chain, chain_law


@njit(cache=True)
def _run_chain(targets, probs, dt, terminal, start, n_runs, max_steps, seed):
    np.random.seed(seed)
    times = np.empty(n_runs)
    ends = np.empty(n_runs, dtype=np.int64)
    m = targets.shape[1]
    for k in range(n_runs):
        i = start
        t = 0.0
        steps = 0
        while i >= 0 and not terminal[i] and steps < max_steps:
            t += dt[i]
            x = np.random.random()
            acc = 0.0
            nxt = targets[i, m - 1]
            for c in range(m):
                acc += probs[i, c]
                if x < acc:
                    nxt = targets[i, c]
                    break
            i = nxt
            steps += 1
        times[k] = t
        ends[k] = i if steps < max_steps else -(1 << 40)
    return times, ends


def simulate_chain(chain: Chain, policy: np.ndarray, start: tuple[int, ...], n_runs: int, seed: int,
                   max_steps: int = 10_000_000) -> tuple[np.ndarray, np.ndarray]:
    """Run the chain from cell ``start`` under ``policy`` until it is absorbed, ``n_runs`` times.

    Returns (times (n_runs,) in seconds, end cells (n_runs,) flat indices; a negative value
    ``-1 - m`` is an exit by move m off an absorbing end; ``-2**40`` a run cut at ``max_steps``).
    """
    targets, probs, dt = chain_law(chain, policy)
    flat = int(np.ravel_multi_index(start, chain.grid.shape))
    return _run_chain(targets, probs, dt, chain.terminal.ravel(), flat, n_runs, max_steps, seed)


@njit(cache=True)
def _run_chain_discounted(targets, probs, dt, cost, terminal, terminal_value, outside, start, n_runs,
                          beta, cutoff, max_steps, seed):
    np.random.seed(seed)
    out = np.empty(n_runs)
    m = targets.shape[1]
    for k in range(n_runs):
        i = start
        total = 0.0
        disc = 1.0
        steps = 0
        while disc > cutoff and steps < max_steps:
            if i < 0:
                total += disc * outside[-1 - i]
                break
            if terminal[i]:
                total += disc * terminal_value[i]
                break
            total += disc * cost[i] * dt[i]
            disc *= np.exp(-beta * dt[i])
            x = np.random.random()
            acc = 0.0
            nxt = targets[i, m - 1]
            for c in range(m):
                acc += probs[i, c]
                if x < acc:
                    nxt = targets[i, c]
                    break
            i = nxt
            steps += 1
        out[k] = total
    return out


def simulate_chain_cost(chain: Chain, policy: np.ndarray, start: tuple[int, ...], n_runs: int, seed: int,
                        cutoff: float = 1e-12, max_steps: int = 10_000_000) -> np.ndarray:
    """Discounted cost of ``n_runs`` runs of the chain from cell ``start`` under ``policy``: per
    step ``disc * c dt`` with ``disc`` the product of exp(-beta dt) over the steps before, plus
    ``disc`` times the terminal or outside value where the run ends (the update the kernels solve).
    A run stops once ``disc < cutoff``. Returns (n_runs,) costs; their mean estimates V(start)."""
    targets, probs, dt = chain_law(chain, policy)
    grid = chain.grid
    n = grid.size
    flat = np.arange(n)
    pol = np.asarray(policy, dtype=np.int64).ravel()
    cost = np.zeros(n)
    for b in range(len(chain.block_div)):
        k = (flat // chain.block_div[b]) % chain.block_mod[b]
        cost += chain.cost[k, pol, b]
    outside = np.empty(2 * len(grid.axes))
    outside[0::2], outside[1::2] = chain.lo_value, chain.hi_value
    s = int(np.ravel_multi_index(start, grid.shape))
    return _run_chain_discounted(targets, probs, dt, cost, chain.terminal.ravel(),
                                 chain.terminal_value.ravel(), outside, s, n_runs, chain.beta, cutoff,
                                 max_steps, seed)
