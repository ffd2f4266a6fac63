"""Reproducible Monte Carlo: one master seed, one child SeedSequence per run, fanned out over
local processes or a Dask cluster with the same rows either way.

``run_one(config, index, seed_sequence) -> dict`` is the one Monte Carlo entry point of every
scenario (each scenario module re-exports it for the registry): run ``index``'s summary row, from
the scenario's own ``run`` hook (its world from the seed, its compiled step loop, its summary)
looked up by the config's ``scenario`` name. A module-level function, so it pickles to the workers
by name; rows come back in run order whatever order the workers finish in.
"""

from __future__ import annotations

import os
from typing import Callable

import numpy as np

RunFn = Callable[[object, int, np.random.SeedSequence], dict]


class DaskMissing(RuntimeError):
    """--scheduler was given but dask.distributed is not installed."""


def run_one(cfg, index: int, seed: np.random.SeedSequence) -> dict:
    """Monte Carlo entry point of every scenario: run ``index``'s summary row, ``{"run": index,
    **run(cfg, seed).summary}`` with the ``run`` of the scenario ``cfg.scenario`` names (its run
    index, where it matters, is the seed's own: run k of ``run_seeds`` has spawn key (k,))."""
    from . import SCENARIOS

    return {"run": index, **SCENARIOS.get(cfg.scenario).run(cfg, seed).summary}


def run_seeds(master: int, runs: int) -> list[np.random.SeedSequence]:
    """The runs' seeds: ``SeedSequence(master).spawn(runs)`` (run k's stream does not depend on
    how many runs there are)."""
    return np.random.SeedSequence(master).spawn(runs)


def run_seed(master: int, k: int) -> np.random.SeedSequence:
    """Run ``k``'s seed alone, equal to ``run_seeds(master, n)[k]`` for any n > k, without making
    the k seeds before it (``--replay K`` costs nothing for a large K)."""
    return np.random.SeedSequence(master, spawn_key=(k,))


def run_index(seed: np.random.SeedSequence) -> int:
    """The run index k of a run's seed (``run_seeds`` / ``run_seed`` give run k spawn key (k,));
    0 for a seed of no study. Scenarios whose runs cycle a setting (obstacle or building counts)
    read it, so ``--replay K`` repeats run K exactly."""
    return int(seed.spawn_key[-1]) if seed.spawn_key else 0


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
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_quiet_worker,
                               initargs=(os.getpid(),))
    try:
        futures = [pool.submit(_run_chunk, fn, cfg, c) for c in chunks]
        for fut in as_completed(futures):
            for row in fut.result():
                rows[row["run"]] = row
            on_done(len(fut.result()))
    except BaseException:
        # Ctrl-C, SIGTERM or a failed run: stop the workers now rather than let them finish
        _stop(pool)
        raise
    pool.shutdown(wait=True)
    return [rows[i] for i in range(runs)]


def _stop(pool) -> None:
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():
            p.kill()


def _quiet_worker(parent: int | None = None) -> None:
    import signal
    import threading

    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    # Ctrl-C reaches the whole process group: the parent alone handles it and stops the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent is not None:
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _watch_parent(parent: int, every: float = 0.5) -> None:
    """Exit this worker once its parent is gone (killed with SIGKILL, it cannot stop us): a
    spawn worker is re-parented then, so its parent pid changes."""
    import time

    while os.getppid() == parent:
        time.sleep(every)
    os._exit(1)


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
