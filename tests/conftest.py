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


def _one_step(chain, policy):
    """The chain's law under ``policy`` (N,) as (P, b): P (N x N CSR) the moves between free
    cells, b (N,) the rest of one step's expected cost (running cost dt c, terminal values and
    absorbing ends' outside values reached), from ``chain_law`` alone (no kernel in it)."""
    import scipy.sparse as sp

    from dubins_nav.mca import chain_law

    if chain.beta != 0.0:
        raise ValueError("the direct solve takes undiscounted chains only")
    pol = np.asarray(policy).ravel().astype(np.int64)
    targets, probs, dt = chain_law(chain, pol)
    n, free = targets.shape[0], ~chain.terminal.ravel()
    flat = np.arange(n)
    cost = sum(chain.cost[(flat // chain.block_div[b]) % chain.block_mod[b], pol, b]
               for b in range(chain.cost.shape[2]))
    code = np.where(targets < 0, -1 - targets, 0)
    outside = np.where(code % 2 == 0, chain.lo_value[code // 2], chain.hi_value[code // 2])
    inside = targets >= 0
    at = np.where(inside, targets, 0)
    ends = chain.terminal.ravel()[at] & inside
    tv = chain.terminal_value.ravel()
    b = np.where(free, dt * cost + (probs * np.where(inside, np.where(ends, tv[at], 0.0), outside)).sum(axis=1),
                 0.0)
    move = (inside & ~ends & free[:, None]).ravel()
    rows = np.repeat(flat, targets.shape[1])
    P = sp.csr_matrix((probs.ravel()[move], (rows[move], targets.ravel()[move])), shape=(n, n))
    return P, b


def exact_policy_value(chain, policy):
    """The value of ``policy`` on an undiscounted chain by a sparse direct solve of its one-step
    law (``_one_step``), flat (N,), terminal cells at their values; cells that never end (a
    singular system) are not meant to be asked about."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    P, b = _one_step(chain, policy)
    free = ~chain.terminal.ravel()
    V = np.where(free, 0.0, chain.terminal_value.ravel())
    A = (sp.identity(P.shape[0], format="csr") - P)[free][:, free]
    V[free] = spsolve(A.tocsc(), b[free])
    return V


def exact_policy_iteration(chain, policy, max_policies: int = 50):
    """Howard's policy iteration with exact evaluations (``exact_policy_value``) from ``policy``
    until no control improves a cell's value by more than 1e-12 relative: (V (N,), policy (N,),
    policies evaluated). Independent of the engine's sweeps and stopping rules."""
    pol = np.asarray(policy).ravel().astype(np.int64).copy()
    laws = [_one_step(chain, np.full(pol.size, u)) for u in range(len(chain.controls))]
    free = ~chain.terminal.ravel()
    for k in range(1, max_policies + 1):
        V = exact_policy_value(chain, pol)
        Q = np.stack([P @ V + b for P, b in laws])
        own = Q[pol, np.arange(pol.size)]
        better = free & (Q.min(axis=0) < own - 1e-12 * np.maximum(1.0, np.abs(own)))
        if not better.any():
            return V, pol, k
        pol = np.where(better, Q.argmin(axis=0), pol)
    raise AssertionError(f"policy iteration did not settle in {max_policies} policies")


def exact_tables(chain, policy):
    """What a value and time table solved with ``policy`` (N,) should hold, by direct solves alone:
    (V, T, policies), V the optimal value by ``exact_policy_iteration`` from ``policy``, T the
    expected time of ``policy`` itself (the time table is that policy's), both flat (N,)."""
    V, _, policies = exact_policy_iteration(chain, policy)
    return V, exact_policy_value(chain.time_chain(), policy), policies


def dense_expected_time(chain, policy):
    """Expected time to the terminal set under ``policy`` by a sparse direct solve of the chain's
    one-step law (``chain_law``, independent of the sweep kernels), flat (N,)."""
    return exact_policy_value(chain.time_chain(), policy)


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


@pytest.fixture
def cli_here(capsys):
    """``cli`` in this process (``run_cli``, from the repository root as ``cli`` runs): a
    CompletedProcess with the exit code and the captured stdout and stderr. For the refusals of
    bad input, which need no process of their own (tests/test_cli.py checks the real entry
    point's exit status and stderr)."""
    import subprocess

    def call(*args: str):
        capsys.readouterr()
        here = os.getcwd()
        os.chdir(ROOT)
        try:
            code = run_cli(*args)
        finally:
            os.chdir(here)
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess([str(a) for a in args], code, out, err)
    return call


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
def nav_cfg():
    """(config, effective yaml) of the demo navigation problem (16 x 18 x 16 x 18), tol 1e-8."""
    from dubins_nav import config

    return config.load(ROOT / "configs/demo/navigation.yaml", ["solver.tol=1e-8"])


@pytest.fixture(scope="session")
def nav_table(nav_cfg, tmp_path_factory):
    """(config, TableData, path) of the demo navigation table."""
    from dubins_nav import tables
    from dubins_nav.problems import navigation
    from dubins_nav.progress import SweepProgress

    cfg, effective = nav_cfg
    data = navigation.solve(cfg, SweepProgress(quiet=True))
    path = tmp_path_factory.mktemp("nav") / "demo_navigation.h5"
    tables.write(path, data, effective)
    return cfg, data, path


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


def png_pixels(path) -> np.ndarray:
    """The RGB pixels of a PNG as floats in [0, 1], (H, W, 3), read by matplotlib.image.imread."""
    from matplotlib import image

    img = np.asarray(image.imread(str(path)), dtype=float)
    assert img.ndim == 3 and img.shape[2] in (3, 4), img.shape
    return img[..., :3]


def colormap_index(img: np.ndarray, cmap: str, tol: float = 0.02) -> np.ndarray:
    """For each pixel the position in [0, 1] along ``cmap`` of the nearest of its 256 colours,
    NaN where no colour of it lies within ``tol`` (Euclidean, RGB): where a figure shows data
    in that colour map, and which values."""
    from matplotlib import colormaps
    from scipy.spatial import cKDTree

    colours = colormaps[cmap](np.linspace(0.0, 1.0, 256))[:, :3]
    d, k = cKDTree(colours).query(img.reshape(-1, 3), distance_upper_bound=tol)
    return np.where(np.isfinite(d), np.minimum(k, 255) / 255.0, np.nan).reshape(img.shape[:2])


def colour_fraction(img: np.ndarray, colour, tol: float = 0.02) -> float:
    """The fraction of pixels within ``tol`` (each channel) of a matplotlib colour."""
    from matplotlib.colors import to_rgb

    return float((np.abs(img - np.array(to_rgb(colour))).max(axis=2) <= tol).mean())
