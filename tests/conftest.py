"""Shared fixtures: small problem configs and solved tables (built once per session)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SMALL_INSPECTION = ["grid.r.points=24", "grid.r.hi=1.2", "grid.phi.step=15*deg", "grid.alpha.step=15*deg",
                    "model.tail.phi_max=15*deg", "model.tail.alpha_max=30*deg", "solver.tol=1e-8",
                    "solver.coarse_levels=0"]


def cli(*args: str, cwd: Path | None = None):
    """Run the real command line (``python -m dubins_nav.cli.main``) and return the CompletedProcess."""
    import subprocess

    env = dict(os.environ, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "2"))
    return subprocess.run([sys.executable, "-m", "dubins_nav.cli.main", *args], capture_output=True,
                          text=True, cwd=cwd or ROOT, env=env, timeout=600)


@pytest.fixture(scope="session")
def small_inspection():
    """(config, effective yaml) of a small inspection problem: 24 x 24 x 24 cells."""
    from dubins_nav import config

    return config.load(ROOT / "configs/ch9_inspection.yaml", SMALL_INSPECTION)


@pytest.fixture(scope="session")
def small_inspection_solution(small_inspection):
    """(config, grid, chain, MinTime) for the small inspection problem."""
    from dubins_nav.pipeline import solve_min_time
    from dubins_nav.problems import inspection
    from dubins_nav.progress import SweepProgress

    cfg, _ = small_inspection
    grid = inspection.grid(cfg)
    sol = solve_min_time(lambda g: inspection.chain(cfg, g), grid, cfg.solver, cfg.model.penalty,
                         SweepProgress(quiet=True), mirror=inspection.mirror(cfg, grid))
    return cfg, grid, inspection.chain(cfg, grid), sol


def dense_expected_time(chain, policy):
    """Expected time to the terminal set under ``policy`` by a sparse direct solve of the chain's
    one-step law (``chain_law``, independent of the sweep kernels), flat (N,); cells that never
    end (a singular system) are not meant to be asked about."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    from dubins_nav.mca import chain_law

    targets, probs, dt = chain_law(chain, np.asarray(policy).ravel())
    n = targets.shape[0]
    free = ~chain.terminal.ravel()
    rows = np.repeat(np.arange(n), targets.shape[1])
    inside = targets.ravel() >= 0
    P = sp.csr_matrix((probs.ravel()[inside], (rows[inside], targets.ravel()[inside])), shape=(n, n))
    A = sp.identity(n, format="csr")[free][:, free] - P[free][:, free]
    T = np.zeros(n)
    T[free] = spsolve(A.tocsc(), dt[free])
    return T


# tiny grids of the demo configs (every table under a second): the hostile-input tests' inputs
TINY = {"inspection": ["grid.r.points=12", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                       "solver.coarse_levels=0"],
        "tailchase": ["grid.r.points=12", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                      "model.tail.phi_max=30*deg", "model.tail.alpha_max=30*deg", "model.tail.r_max=0.4",
                      "solver.coarse_levels=0"],
        "waypoint": ["grid.r.points=12", "grid.phi.step=30*deg", "solver.coarse_levels=0"],
        "obstacle": ["grid.r.points=12", "grid.phi.step=30*deg", "solver.coarse_levels=0"]}


def run_cli(*args: str) -> int:
    """The command line in this process (``dubins_nav.cli.main.run``): its exit code."""
    from dubins_nav.cli.main import run

    return run([str(a) for a in args])


@pytest.fixture(scope="session")
def tiny_tables(tmp_path_factory):
    """{problem: path} of tiny tables solved from configs/demo/*.yaml, made once per session."""
    out = tmp_path_factory.mktemp("tiny_tables")
    paths = {}
    for problem, sets in TINY.items():
        paths[problem] = out / f"{problem}.h5"
        args = ["solve", problem, ROOT / f"configs/demo/{problem}.yaml", "-o", paths[problem], "-q"]
        for s in sets:
            args += ["--set", s]
        assert run_cli(*args) == 0, problem
    return paths


@pytest.fixture(scope="session")
def tracking_tables(tmp_path_factory):
    """(shadow table path, orbit table path) solved from configs/demo/tracking.yaml (chapter 10)."""
    from dubins_nav import config, tables
    from dubins_nav.problems import tracking
    from dubins_nav.progress import SweepProgress

    folder = tmp_path_factory.mktemp("tracking")
    paths = []
    for kind in ("shadow", "orbit"):
        cfg, effective = config.load(ROOT / "configs/demo/tracking.yaml", [f"table={kind}"])
        path = folder / f"demo_{kind}.h5"
        tables.write(path, tracking.solve(cfg, SweepProgress(quiet=True)), effective)
        paths.append(path)
    return tuple(paths)
