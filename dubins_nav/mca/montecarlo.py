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
