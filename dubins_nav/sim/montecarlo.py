"""Reproducible Monte Carlo: one master seed, one child SeedSequence per run, fanned out over
local processes or a Dask cluster with the same rows either way.

``run_one(config, index, seed_sequence) -> dict`` must be a module-level function (it is pickled
to the workers); rows come back in run order whatever order the workers finish in.
"""

from __future__ import annotations

import os
from typing import Callable

import numpy as np

RunFn = Callable[[object, int, np.random.SeedSequence], dict]


class DaskMissing(RuntimeError):
    """--scheduler was given but dask.distributed is not installed."""


def run_seeds(master: int, runs: int) -> list[np.random.SeedSequence]:
    """The runs' seeds: ``SeedSequence(master).spawn(runs)`` (run k's stream does not depend on
    how many runs there are)."""
    return np.random.SeedSequence(master).spawn(runs)


def _run_chunk(fn: RunFn, cfg, items: list[tuple[int, np.random.SeedSequence]]) -> list[dict]:
    return [fn(cfg, i, s) for i, s in items]


def _chunks(runs: int, seeds, parts: int) -> list[list[tuple[int, np.random.SeedSequence]]]:
    size = max(1, -(-runs // parts))
    items = list(enumerate(seeds))
    return [items[k:k + size] for k in range(0, runs, size)]


def run_many(fn: RunFn, cfg, runs: int, seed: int, workers: int | None = None,
             scheduler: str | None = None, on_done: Callable[[int], None] | None = None) -> list[dict]:
    """Run ``fn`` for runs 0 .. runs-1 with seeds from ``seed``; ``on_done(k)`` after k more runs.

    workers: local processes (default: the CPU count, at most runs; 1 runs in this process);
    scheduler: a Dask scheduler address (``tcp://host:8786``), or ``local`` for an in-process
    cluster; the workers must import dubins_nav and see the table files at the same paths."""
    seeds = run_seeds(seed, runs)
    on_done = on_done or (lambda k: None)
    if scheduler:
        return _run_dask(fn, cfg, runs, seeds, scheduler, on_done)
    workers = min(workers or os.cpu_count() or 1, runs)
    if workers <= 1:
        rows = []
        for i, s in enumerate(seeds):
            rows.append(fn(cfg, i, s))
            on_done(1)
        return rows
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn: no forked copies of rich's refresh thread or numba's thread pool
    ctx = multiprocessing.get_context("spawn")
    chunks = _chunks(runs, seeds, workers * 8)
    rows: dict[int, dict] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_quiet_worker) as pool:
        futures = [pool.submit(_run_chunk, fn, cfg, c) for c in chunks]
        for fut in as_completed(futures):
            for row in fut.result():
                rows[row["run"]] = row
            on_done(len(fut.result()))
    return [rows[i] for i in range(runs)]


def _quiet_worker() -> None:
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def _run_dask(fn, cfg, runs, seeds, scheduler, on_done) -> list[dict]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise DaskMissing("--scheduler needs dask.distributed: pip install 'dubins-nav[dask]' "
                          "(or pip install 'dask[distributed]')") from None
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False) if scheduler == "local" else None
    try:
        with Client(cluster or scheduler) as client:
            n = max(1, len(client.scheduler_info().get("workers", {})))
            chunks = _chunks(runs, seeds, n * 8)
            futures = client.map(_run_chunk, [fn] * len(chunks), [cfg] * len(chunks), chunks, pure=False)
            rows: dict[int, dict] = {}
            for fut in as_completed(futures):
                part = fut.result()
                for row in part:
                    rows[row["run"]] = row
                on_done(len(part))
    finally:
        if cluster is not None:
            cluster.close()
    return [rows[i] for i in range(runs)]
