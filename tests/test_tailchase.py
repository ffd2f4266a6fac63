"""Chapters 4/7 tail chase: role swap, both roles, the avoidance iteration, Monte Carlo of the chain."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import ROOT
from dubins_nav import config
from dubins_nav.mca.montecarlo import simulate_chain
from dubins_nav.problems import tailchase
from dubins_nav.progress import SweepProgress

SMALL = ["grid.r.points=16", "grid.r.hi=0.8", "grid.phi.step=20*deg", "grid.alpha.step=20*deg",
         "model.tail.phi_max=20*deg", "model.tail.alpha_max=40*deg", "model.tail.r_max=0.2",
         "model.v_red=0.07", "solver.tol=1e-7", "solver.coarse_levels=0"]


@pytest.fixture(scope="module")
def small():
    cfg, _ = config.load(ROOT / "configs/ch7_tailchase.yaml", SMALL)
    return cfg, tailchase.solve(cfg, SweepProgress(quiet=True))


def test_role_swap_applied_twice_returns_the_original_cell():
    cfg, _ = config.load(ROOT / "configs/ch7_tailchase.yaml", SMALL)
    g = tailchase.grid(cfg)
    once = tailchase.swap_index(g)
    flat = np.ravel_multi_index(once, g.shape)
    twice = flat.ravel()[flat.ravel()]  # map the mapped cell again
    assert np.array_equal(twice, np.arange(g.size))
    # and in continuous coordinates, with wrap: (r, pi + phi - alpha, -alpha)
    phi, alpha = 2.9, -2.5
    p1, a1 = g.axes[1].wrap(np.pi + phi - alpha), g.axes[2].wrap(-alpha)
    p2, a2 = g.axes[1].wrap(np.pi + p1 - a1), g.axes[2].wrap(-a1)
    assert abs(p2 - phi) < 1e-12 and abs(a2 - alpha) < 1e-12


def test_red_table_equals_blue_table_of_the_swapped_problem(small):
    cfg, data = small
    m = cfg.model
    swapped = dataclasses.replace(cfg, model=dataclasses.replace(
        m, v_blue=m.v_red, v_red=m.v_blue, sigma_red=m.sigma_blue, sigma_blue=m.sigma_red,
        controls_blue=m.controls_red, controls_red=m.controls_blue, avoidance="none"))
    other = tailchase.solve(swapped, SweepProgress(quiet=True))
    for name in ("value", "time", "control"):
        assert np.max(np.abs(other.groups["blue"][name] - data.groups["red"][name])) < 1e-9, name


def test_avoidance_set_grows_ends_and_leaves_no_unsafe_cell(small):
    cfg, data = small
    blue, red = data.groups["blue"], data.groups["red"]
    ga = data.group_attrs["blue"]
    sizes = list(ga["avoidance_size"])
    assert ga["avoidance_final"] == 1 and ga["avoidance_passes"] >= 1
    assert sizes == sorted(sizes) and all(a > 0 for a in ga["avoidance_added"])
    s = tailchase.sets(cfg, data.grid)
    tail, collision = s.target, s.collision
    assert np.all(blue["avoid"][collision]) and not np.any(blue["avoid"] & tail)
    assert sizes[-1] == blue["avoid"].sum()
    # the final blue policy leaves no cell where red would be first
    M, reach = cfg.model.penalty, cfg.model.reach_probability
    T_red = tailchase.time_to_tail(red["time"], red["hazard"], M, reach, True)
    left = tailchase.unsafe_cells(blue["time"], T_red[tailchase.swap_index(data.grid)], ~tail & ~blue["avoid"])
    assert left.sum() == 0


def test_blue_plain_is_blue_before_avoidance(small):
    """``blue_plain`` (u_B^* of section 4.6) avoids only the collision disc, and more avoided
    cells (value M) can only raise blue's cost-to-go."""
    cfg, data = small
    plain, blue = data.groups["blue_plain"], data.groups["blue"]
    collision = tailchase.sets(cfg, data.grid).collision
    assert np.array_equal(plain["avoid"], collision)
    assert np.all(blue["value"] >= plain["value"] - 1e-6)
    assert np.any(blue["value"] > plain["value"] + 1.0)


def test_unbounded_times_compare_as_documented():
    Tb = np.array([1.0, np.inf, np.inf, 5.0])
    Tr = np.array([2.0, 3.0, np.inf, np.nan])
    assert tailchase.unsafe_cells(Tb, Tr, np.ones(4, bool)).tolist() == [False, True, False, False]
    # a cell that mostly ends in the avoidance set never reaches the tail: unbounded time
    T = np.array([3.0, 3.0, 3.0])
    H = np.array([0.0, 4000.0, 6000.0])
    assert tailchase.time_to_tail(T, H, 1e4, 0.5, True).tolist() == [3.0, 3.0, np.inf]
    assert np.all(np.isinf(tailchase.time_to_tail(T, H, 1e4, 0.5, False)))


def test_chain_monte_carlo_matches_final_blue_time_and_hazard(small):
    cfg, data = small
    g, blue = data.grid, data.groups["blue"]
    chain = tailchase.role_chain(cfg, g, "blue", blue["avoid"].astype(bool))
    # the stored policy as control indices
    policy = np.searchsorted(np.array(cfg.model.controls_blue), blue["control"]).astype(np.int8)
    M, n = cfg.model.penalty, 4000
    free = ~chain.terminal
    p = np.where(free, blue["hazard"] / M, -1)
    risky = tuple(int(i) for i in np.unravel_index(np.argmax(np.where(p < 0.8, p, -1)), g.shape))
    assert p[risky] > 0.05
    T = np.where(free, blue["time"], np.nan)
    slowest = tuple(int(i) for i in np.unravel_index(np.nanargmax(T), g.shape))
    typical = tuple(int(i) for i in np.unravel_index(np.nanargmin(np.abs(T - np.nanmedian(T))), g.shape))
    for k, cell in enumerate([slowest, typical, risky]):
        assert free[cell]
        times, ends = simulate_chain(chain, policy, cell, n, seed=7 + k)
        assert np.all(ends >= 0)
        hit = chain.terminal_value.ravel()[ends] == M
        se_t = times.std(ddof=1) / math.sqrt(n)
        p_mc = hit.mean()
        se_p = math.sqrt(max(p_mc * (1 - p_mc), 1 / n) / n)
        T, h = float(blue["time"][cell]), float(blue["hazard"][cell]) / M
        assert abs(times.mean() - T) < 4 * se_t + 1e-4 * T, (cell, T, times.mean(), se_t)
        assert abs(p_mc - h) < 4 * se_p + 1e-4, (cell, h, p_mc, se_p)


def test_avoidance_swallowing_everything_is_an_error(monkeypatch):
    # cells next to the tail always keep a tiny blue time, so no real parameters swallow the whole
    # space; force the comparison to mark every candidate to exercise the documented error
    cfg, _ = config.load(ROOT / "configs/ch7_tailchase.yaml", SMALL)
    monkeypatch.setattr(tailchase, "unsafe_cells", lambda Tb, Tr, candidates: candidates)
    with pytest.raises(tailchase.NoControl, match="no control for blue exists"):
        tailchase.solve(cfg, SweepProgress(quiet=True))


def test_tables_on_the_mirror_half_equal_the_whole_grids(small):
    """Both roles and every avoidance pass solved on the mirror half (phi in [-pi, 0], the default)
    and unfolded give the whole grid's tables (solver.mirror: false): values and times within 1e-9
    relative at tol 1e-7, the same avoidance set, the controls the same but for ties: u and -u on
    cells that are their own image (phi and alpha each -pi or 0), and elsewhere near-ties only:
    where the two differ, the half's control is within 1e-6 of the best one-step backup of the
    whole grid's values (chain_law), as the whole grid's own is (measured: blue 8 and red 38 of
    5,184 cells differ)."""
    from dubins_nav.mca import chain_law

    cfg, half = small
    whole = tailchase.solve(dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, mirror=False)),
                            SweepProgress(quiet=True))
    g = tailchase.grid(cfg)
    own = np.zeros(g.shape, dtype=bool)
    for j1 in (0, g.shape[1] // 2):
        for j2 in (0, g.shape[2] // 2):
            own[:, j1, j2] = True
    assert set(half.groups) == set(whole.groups) and "blue_plain" in half.groups
    assert half.group_attrs["blue"]["avoidance_passes"] >= 1   # the passes ran on the half too
    for grp in half.groups:
        a, b = half.groups[grp], whole.groups[grp]
        assert half.solver[grp]["value"]["method"].endswith("+mirror"), grp
        for name in ("value", "time"):
            fin = np.isfinite(b[name])
            assert np.array_equal(fin, np.isfinite(a[name])), (grp, name)
            err = np.abs(a[name][fin] - b[name][fin]) / np.maximum(np.abs(b[name][fin]), 1.0)
            assert err.max() < 1e-9, (grp, name, err.max())
        assert np.array_equal(a["avoid"], b["avoid"]), grp
        differ = a["control"] != b["control"]
        tie = differ & own
        assert np.all(a["control"][tie] == -b["control"][tie]), grp
        role = "red" if grp == "red" else "blue"
        chain = tailchase.role_chain(cfg, g, role, None if grp != "blue" else a["avoid"])
        V = b["value"].ravel()
        backups = []
        for k in range(len(chain.controls)):
            targets, probs, dt = chain_law(chain, np.full(g.size, k, dtype=np.int8))
            inside = targets >= 0
            backups.append(dt + np.where(inside, probs * V[np.where(inside, targets, 0)], 0.0).sum(axis=1))
        backups = np.array(backups)[:, differ.ravel()]
        pick = [np.flatnonzero(np.isclose(chain.controls, u))[0] for u in a["control"][differ]]
        gap = backups[pick, np.arange(len(pick))] - backups.min(axis=0)
        assert np.all(gap <= 1e-6 * np.maximum(1.0, np.abs(V[differ.ravel()]))), (grp, gap.max())
