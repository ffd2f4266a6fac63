"""The chapter 5/8 obstacle tables: hazard H (5.24) and the safe configuration (8.31)-(8.32).

Independent checks: Monte Carlo of the Markov chain (exact for the table, 4 standard errors) and
Monte Carlo of the continuous model, a Cartesian Dubins vehicle (5.1)-(5.3) with a Brownian
obstacle (5.4)-(5.5) driven by the stored policy, within Monte Carlo error plus a stated
discretization tolerance.
"""

import math

import numpy as np
import pytest

from conftest import ROOT, cli
from dubins_nav import config
from dubins_nav.mca.montecarlo import simulate_chain
from dubins_nav.pipeline import solve_min_time
from dubins_nav.problems import obstacle
from dubins_nav.progress import SweepProgress

SMALL = ["grid.r.points=41", "grid.phi.step=10*deg", "solver.tol=1e-8", "solver.coarse_levels=0"]
N_CHAIN = 4000
N_SDE = 2000


def _solve(name, extra=SMALL):
    cfg, _ = config.load(ROOT / f"configs/{name}.yaml", list(extra))
    g = obstacle.grid(cfg)
    sol = solve_min_time(lambda gg: obstacle.chain(cfg, gg), g, cfg.solver, cfg.model.penalty,
                         SweepProgress(quiet=True))
    return cfg, g, obstacle.chain(cfg, g), sol


@pytest.fixture(scope="module")
def hazard():
    return _solve("ch5_obstacle")


@pytest.fixture(scope="module")
def safe():
    return _solve("ch8_obstacle_safe")


# the Cartesian check runs on a grid twice as fine as the paper's (201 x 144, about a second to
# solve). Measured from (r, phi) = (0.3, 0) (4000 runs): P table - P SDE = 0.03 / 0.08 / 0.04
# (hazard) and 0.06 / 0.08 / 0.04 (safe) on the 41 x 36, 101 x 72 and 201 x 144 grids: the
# upwind chain's numerical diffusion (v dr / 2 = 1e-3 against sigma^2 / 2 = 7.6e-4) overstates
# the collision probability; times are 4-10 % short.
PAPER = ["grid.r.points=201", "grid.phi.step=2.5*deg", "solver.tol=1e-8", "solver.coarse_levels=0"]


@pytest.fixture(scope="module")
def paper():
    return {"hazard": _solve("ch5_obstacle", PAPER), "safe": _solve("ch8_obstacle_safe", PAPER)}


def _cell(grid, r, phi_deg):
    return tuple(int(i) for i in grid.nearest(np.array([r, math.radians(phi_deg)])))


def test_solves_converged_and_hazard_is_a_probability(hazard, safe):
    for cfg, grid, chain, sol in (hazard, safe):
        assert sol.value.stats.converged and sol.time.stats.converged
    cfg, grid, chain, sol = hazard
    H, M = sol.value.V, cfg.model.penalty
    collision = obstacle.sets(cfg, grid).collision
    assert np.all(H[collision] == M)
    assert np.all((H >= -1e-6) & (H <= M + 1e-6))
    # moving away from the obstacle at R_max, the chain leaves at once: H small on the last row
    assert H[-1].max() / M < 0.05


def _chain_mc(cfg, grid, chain, sol, cell, seed, hazard_of):
    times, ends = simulate_chain(chain, sol.value.policy, cell, N_CHAIN, seed)
    assert np.all(ends > -(1 << 40)), "every run must end"
    hit = np.zeros(N_CHAIN, dtype=bool)
    inside = ends >= 0
    hit[inside] = chain.terminal_value.ravel()[ends[inside]] == cfg.model.penalty
    p_hat = hit.mean()
    se_p = math.sqrt(max(p_hat * (1 - p_hat), 1.0 / N_CHAIN) / N_CHAIN)
    se_t = times.std(ddof=1) / math.sqrt(N_CHAIN)
    return p_hat, se_p, times.mean(), se_t, hazard_of[cell] / cfg.model.penalty, sol.time.V[cell]


CELLS = [(0.3, 0.0), (0.2, 30.0), (0.5, -20.0), (1.0, 60.0)]


@pytest.mark.parametrize("which", ["hazard", "safe"])
def test_chain_monte_carlo_matches_hit_probability_and_time(which, hazard, safe):
    """The chain under the stored policy: collision frequency = H/M (5.34) and mean time = `time`,
    within 4 Monte Carlo standard errors (no discretization tolerance: it is the same chain)."""
    cfg, grid, chain, sol = hazard if which == "hazard" else safe
    H = sol.value.V if which == "hazard" else sol.value.V - sol.time.V
    for k, (r, ph) in enumerate(CELLS):
        cell = _cell(grid, r, ph)
        p_hat, se_p, t_hat, se_t, p, T = _chain_mc(cfg, grid, chain, sol, cell, 10 + k, H)
        print(which, (r, ph), f"P table {p:.4f} chain MC {p_hat:.4f} +- {se_p:.4f} | "
              f"T table {T:.3f} chain MC {t_hat:.3f} +- {se_t:.3f}")
        assert abs(p_hat - p) < 4 * se_p, (which, cell, p, p_hat, se_p)
        assert abs(t_hat - T) < 4 * se_t + 1e-6 * T, (which, cell, T, t_hat, se_t)


def simulate_cartesian(cfg, grid, control, terminal, collision, r0, phi0, n, seed, dt=0.01, t_max=100.0):
    """Cartesian Dubins vehicle (exact arcs per step) + Brownian obstacle (Euler, sqrt(dt)),
    the control read from the table's nearest cell (as a table-driven controller does). A run
    ends when its nearest cell is terminal (a collision if that cell is in the disc r <= d), or
    beyond R_max + dr/2 (the chain's absorbing end; the safe chain reflects there). Returns
    (collided (n,), time (n,))."""
    m = cfg.model
    rng = np.random.default_rng(seed)
    x, y, th = np.zeros(n), np.zeros(n), np.zeros(n)
    xo, yo = np.full(n, r0 * math.cos(phi0)), np.full(n, r0 * math.sin(phi0))
    t, done, hit = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    r_ax = grid.axes[0]
    for _ in range(int(t_max / dt)):
        dx, dy = xo - x, yo - y
        r = np.hypot(dx, dy)
        phi = np.mod(np.arctan2(dy, dx) - th + math.pi, 2 * math.pi) - math.pi  # (5.22)-(5.23)
        idx = grid.nearest(np.stack([r, phi], axis=-1))
        end = terminal[idx] | (r > r_ax.hi + 0.5 * r_ax.step)
        new = end & ~done
        hit |= new & collision[idx]
        done |= end
        if done.all():
            break
        u = control[idx]
        safe_u = np.where(u == 0, 1.0, u)
        nx = np.where(u == 0, x + m.v * dt * np.cos(th), x + m.v / safe_u * (np.sin(th + u * dt) - np.sin(th)))
        ny = np.where(u == 0, y + m.v * dt * np.sin(th), y - m.v / safe_u * (np.cos(th + u * dt) - np.cos(th)))
        live = ~done
        x, y, th = np.where(live, nx, x), np.where(live, ny, y), np.where(live, th + u * dt, th)
        s = m.sigma * math.sqrt(dt)
        xo = np.where(live, xo + s * rng.standard_normal(n), xo)
        yo = np.where(live, yo + s * rng.standard_normal(n), yo)
        t = np.where(live, t + dt, t)
    assert done.all(), "every run must end within t_max"
    return hit, t


# the MCA on the 201 x 144 grid against the continuous model: stated discretization tolerances on
# the collision probability (absolute) and the expected time (relative)
P_TOL, T_TOL = 0.06, 0.15


@pytest.mark.slow
@pytest.mark.parametrize("which", ["hazard", "safe"])
def test_cartesian_monte_carlo_matches_table(which, paper):
    cfg, grid, chain, sol = paper[which]
    H = sol.value.V if which == "hazard" else sol.value.V - sol.time.V
    control = sol.value.control
    errs = []
    for k, (r, ph) in enumerate(CELLS):
        cell = _cell(grid, r, ph)
        r0, phi0 = (float(ax.coords()[i]) for ax, i in zip(grid.axes, cell))
        hit, t = simulate_cartesian(cfg, grid, control, chain.terminal, obstacle.sets(cfg, grid).collision, r0, phi0, N_SDE, 50 + k)
        p, T = H[cell] / cfg.model.penalty, sol.time.V[cell]
        se_p = math.sqrt(max(hit.mean() * (1 - hit.mean()), 1.0 / N_SDE) / N_SDE)
        se_t = t.std(ddof=1) / math.sqrt(N_SDE)
        print(which, (r0, round(math.degrees(phi0))), "P table", round(p, 4), "MC", round(hit.mean(), 4),
              "+-", round(se_p, 4), "| T table", round(T, 3), "MC", round(t.mean(), 3), "+-", round(se_t, 3))
        errs.append((abs(hit.mean() - p) - 4 * se_p, abs(t.mean() - T) - 4 * se_t - T_TOL * T))
    for (ep, et), (r, ph) in zip(errs, CELLS):
        assert ep < P_TOL, (which, r, ph, ep)
        assert et < 0, (which, r, ph, et)


def test_cli_solves_the_demo_obstacle_tables(tmp_path):
    from dubins_nav.tables import Table

    for model in ("hazard", "safe"):
        out = tmp_path / f"o_{model}.h5"
        res = cli("solve", "obstacle", str(ROOT / "configs/demo/obstacle.yaml"), "-o", str(out), "-q",
                  "--threads", "1", "--set", f"model.model={model}")
        assert res.returncode == 0, res.stderr
        t = Table(out)
        P = np.asarray(t.array("probability"))
        assert t.problem == "obstacle" and P.shape == (41, 36)
        assert np.all(P[:2] == 1) and 0 <= P.min() and P.max() <= 1 + 1e-6  # r <= d = 0.1: rows 0, 1


def test_hazard_is_value_minus_time_and_never_below_zero():
    # the demo table's safe model left V and T one unit of rounding apart (H = -5.6e-17) in a cell
    # that never collides: H = M P >= 0, so the difference is taken at 0 there, and kept elsewhere
    from types import SimpleNamespace

    from dubins_nav.pipeline import MinTime

    V = np.array([0.3181984701418501, 5.0, 1.0e4, 0.0])
    T = np.array([0.31819847014185015, 2.0, 3.0, 0.0])
    H = MinTime(SimpleNamespace(V=V), SimpleNamespace(V=T), None).hazard
    assert V[0] - T[0] < 0
    assert H.tolist() == [0.0, 3.0, 1.0e4 - 3.0, 0.0]


def test_config_refuses_an_obstacle_smaller_than_the_first_row(cli_here):
    res = cli_here("solve", "obstacle", str(ROOT / "configs/demo/obstacle.yaml"), "--set", "model.d=0.01")
    assert res.returncode == 2 and "model.d" in res.stderr
