"""Chapter 10's discounted tables: the chain against closed forms and against its own Monte Carlo."""

import math

import numpy as np
import pytest

from conftest import ROOT
from dubins_nav import config
from dubins_nav.grid import Axis, Grid
from dubins_nav.mca import BlockModel, build_chain, optimal_value
from dubins_nav.mca.montecarlo import simulate_chain_cost

BETA = 0.5


def test_discounted_pure_drift_matches_the_closed_form():
    # move left at speed b, running cost c, stop at x = 0: V = c (1 - exp(-beta x / b)) / beta.
    # The chain moves one cell per dt = h / b, so V_k = c dt (1 - g^k) / (1 - g), g = exp(-beta dt),
    # exactly; it differs from the continuum by the factor beta dt / (1 - g) = 1 + O(h).
    b, c = 0.8, 3.0
    errors = []
    for n in (51, 101):
        g = Grid((Axis.span("x", 0.0, 2.0, n),))
        term = np.zeros(n, bool)
        term[0] = True
        blk = BlockModel(0, 1, (np.full((1, n), -b),), (0.0,), cost=c)
        res = optimal_value(build_chain(g, [blk], [0.0], term, 0.0, beta=BETA), 1e-13, 10**5)
        x, h = g.axes[0].coords(), g.axes[0].step
        dt = h / b
        gam = math.exp(-BETA * dt)
        k = np.arange(n)
        assert np.max(np.abs(res.V - c * dt * (1 - gam ** k) / (1 - gam))) < 1e-10
        err = np.max(np.abs(res.V - c * (1 - np.exp(-BETA * x / b)) / BETA))
        assert err < c * dt / 2  # (beta dt / (1 - g) - 1) c / beta < c dt / 2
        errors.append(err)
    assert 1.8 < errors[0] / errors[1] < 2.2  # first order in h


def exit_chain(n, M=100.0, S=0.5, L=2.0):
    g = Grid((Axis.span("x", 0.0, L, n),))
    term = np.zeros(n, bool)
    term[[0, -1]] = True
    blk = BlockModel(0, 1, (np.zeros((1, n)),), (np.full((1, n), S),), cost=0.0)
    return g, build_chain(g, [blk], [0.0], term, M, beta=BETA)


def test_discounted_exit_matches_the_closed_form_and_the_chain_monte_carlo():
    # Brownian motion (variance rate S) on (0, L), worth M at either end when it gets there:
    # V = M E[exp(-beta tau)] = M cosh(k (x - L/2)) / cosh(k L/2), k = sqrt(2 beta / S)
    M, S, L = 100.0, 0.5, 2.0
    kk = math.sqrt(2 * BETA / S)
    errors = []
    for n in (41, 81):
        g, ch = exit_chain(n, M, S, L)
        res = optimal_value(ch, 1e-12, 10**6)
        assert res.stats.converged
        x = g.axes[0].coords()
        errors.append(np.max(np.abs(res.V - M * np.cosh(kk * (x - L / 2)) / math.cosh(kk * L / 2))))
    assert errors[0] < 0.05 and errors[1] < errors[0] / 3  # second order (no drift)
    # the chain itself, run 20,000 times from x = 0.5: its mean discounted value is V there
    i = int(round(0.5 / g.axes[0].step))
    costs = simulate_chain_cost(ch, res.policy, (i,), 20_000, seed=3)
    se = costs.std(ddof=1) / math.sqrt(len(costs))
    assert abs(costs.mean() - res.V[i]) < 4 * se
    assert se < 0.5


@pytest.fixture(scope="module")
def demo():
    from dubins_nav.problems import tracking

    cfg, _ = config.load(ROOT / "configs/demo/tracking.yaml", ["solver.tol=1e-7"])
    g = tracking.grid(cfg)
    ch = tracking.chain(cfg, g)
    return cfg, g, ch, optimal_value(ch, cfg.solver.tol, cfg.solver.max_sweeps, V0=cfg.model.penalty)


def test_tracking_table_is_its_chain_monte_carlo(demo):
    # (10.24) under the solved policy, simulated on the chain: running cost (r_T - d)^2 dt
    # discounted, M on reaching r_o <= D; the means match V within 4 standard errors
    cfg, g, ch, res = demo
    assert res.stats.converged
    for start in [(3, 4, 5, 8), (6, 12, 2, 0), (9, 0, 1, 8)]:
        costs = simulate_chain_cost(ch, res.policy, start, 4000, seed=sum(start))
        se = costs.std(ddof=1) / math.sqrt(len(costs))
        assert abs(costs.mean() - res.V[start]) < 4 * se + 1e-6 * res.V[start], (start, costs.mean(), res.V[start], se)
    # the penalty set holds M; off it, near the orbit with the obstacle far, the value is far less
    r_o = g.axes[2].coords()
    assert np.all(res.V[:, :, r_o <= cfg.model.D] == cfg.model.penalty)
    i_d = int(np.argmin(np.abs(g.axes[0].coords() - cfg.model.d)))
    assert res.V[i_d, :, -1].min() < 0.1 * cfg.model.penalty


def test_orbit_table_is_mirror_symmetric_and_best_abeam_at_d():
    from dubins_nav.problems import tracking

    cfg, _ = config.load(ROOT / "configs/demo/tracking.yaml", ["table=orbit", "grid.r_T.points=41",
                                                               "grid.phi_T.points=36", "solver.tol=1e-9"])
    g = tracking.grid(cfg)
    res = optimal_value(tracking.chain(cfg, g), cfg.solver.tol, 10**6)
    V = res.V
    n = g.axes[1].n
    mirror = V[:, (n - np.arange(n)) % n]
    assert np.max(np.abs(V - mirror)) < 1e-6 * V.max()
    i, j = np.unravel_index(np.argmin(V), V.shape)
    r, phi = g.axes[0].coords()[i], g.axes[1].coords()[j]
    # the best place: on the orbit with the target abeam, either way round
    assert abs(r - cfg.model.d) <= 2 * g.axes[0].step
    assert abs(abs(phi) - math.pi / 2) <= 2 * g.axes[1].step


def test_paper_grid_prints_its_estimate_and_is_refused_where_it_does_not_fit(tmp_path, cli_here, monkeypatch):
    """The text's 907 M cells fit this project's machines (about 5 GiB by the lean settings of the
    config); on a machine with 4 GiB available the solve is refused, before anything is allocated."""
    from dubins_nav.mca import chain

    monkeypatch.setattr(chain, "_least_limit", lambda: ("memory (4 GiB here)", 4 * 2**30))
    out = tmp_path / "paper.h5"
    p = cli_here("solve", "tracking", "configs/ch10_tracking_paper.yaml", "-o", str(out))
    assert p.returncode == 2
    assert "200x360x100x126: 907,200,000 cells x 3 controls" in p.stderr
    err = [line for line in p.stderr.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "GiB" in err[0] and "Traceback" not in p.stderr
    assert not out.exists()


def test_bad_tracking_config_names_the_key(tmp_path, cli_here):
    p = cli_here("solve", "tracking", "configs/demo/tracking.yaml", "--set", "model.d=30", "-o", str(tmp_path / "x.h5"))
    assert p.returncode == 2
    assert "model.d: got 30 m; expected more than the turn radius" in p.stderr


def test_shadow_table_on_its_mirror_half_equals_the_whole_grids():
    """``dubins-nav solve tracking``'s 4-D table solved on its mirror half (12 x 9 x 12 x 16, the
    default) and unfolded equals the whole grid's solve (solver.mirror: false) to 1e-8 relative
    at tol 1e-8 (measured 2.4e-12); the controls differ only on cells that are their own mirror image, where u and
    -u tie exactly."""
    import dataclasses

    from dubins_nav.problems import tracking
    from dubins_nav.progress import SweepProgress

    cfg, _ = config.load(ROOT / "configs/demo/tracking.yaml", ["solver.tol=1e-8"])
    g = tracking.grid(cfg)
    assert tracking.solved_grid(cfg, g).shape == (12, 9, 12, 16)
    half = tracking.solve(cfg, SweepProgress(quiet=True))
    whole = tracking.solve(dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, mirror=False)),
                           SweepProgress(quiet=True))
    assert half.solver["/"]["value"]["method"].endswith("+mirror")
    a, b = half.whole(), whole.whole()
    scale = np.maximum(np.abs(b["value"]), 1.0)
    assert np.max(np.abs(a["value"] - b["value"]) / scale) < 1e-8
    differ = a["control"] != b["control"]
    own = np.zeros(g.shape, dtype=bool)
    for j1 in (0, g.shape[1] // 2):
        for j3 in (0, g.shape[3] // 2):
            own[:, j1, :, j3] = True
    assert np.all(own[differ]) and np.all(a["control"][differ] == -b["control"][differ])
