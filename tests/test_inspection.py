"""The chapter 6/9 inspection table: sets, Monte Carlo of the chain, the switching threshold."""

import math

import numpy as np
import pytest

from dubins_nav.mca.montecarlo import simulate_chain
from dubins_nav.pipeline import smallest_nonzero
from dubins_nav.problems import inspection

N_RUNS = 4000


def test_tail_and_penalty_sets_partition_the_first_rows(small_inspection_solution):
    cfg, grid, chain, _ = small_inspection_solution
    s = inspection.sets(cfg, grid)
    tail, pen = s.target, s.penalty
    assert not np.any(tail & pen)
    assert np.all((tail | pen)[0]) and not np.any((tail | pen)[1:])  # r_max = r_min: first row only
    # 15-degree steps, |phi| <= 15 deg and |alpha| <= 30 deg: 3 x 5 sector cells
    assert tail.sum() == 15


def _check_state(chain, sol, cell, M, seed):
    times, ends = simulate_chain(chain, sol.value.policy, cell, N_RUNS, seed)
    assert np.all(ends >= 0), "every run must be absorbed in the terminal set"
    in_p = (chain.terminal_value.ravel()[ends] == M)
    T, H = sol.time.V[cell], sol.hazard[cell]
    se_t = times.std(ddof=1) / math.sqrt(N_RUNS)
    p_hat = in_p.mean()
    se_p = math.sqrt(max(p_hat * (1 - p_hat), 1.0 / N_RUNS) / N_RUNS)
    return T, times.mean(), se_t, H / M, p_hat, se_p


def test_chain_monte_carlo_matches_expected_time_and_hazard(small_inspection_solution):
    """Mean absorption time of the chain under the computed policy agrees with `time`, and the
    fraction absorbed in P with `hazard / M`, within 4 Monte Carlo standard errors."""
    cfg, grid, chain, sol = small_inspection_solution
    M = cfg.model.penalty
    p = sol.hazard / M
    # fixed states: far behind, beside, and the free cell where P is most likely
    free = ~chain.terminal
    risky = np.unravel_index(np.argmax(np.where(free, p, -1)), grid.shape)
    cells = [(12, 12, 12), (20, 6, 18), (3, 16, 4), tuple(int(i) for i in risky)]
    assert p[risky] > 0.05, "the check needs a state with a real chance of ending in P"
    for k, cell in enumerate(cells):
        T, t_mc, se_t, h, p_mc, se_p = _check_state(chain, sol, cell, M, seed=100 + k)
        assert abs(t_mc - T) < 4 * se_t + 1e-6 * T, (cell, T, t_mc, se_t)
        assert abs(p_mc - h) < 4 * se_p, (cell, h, p_mc, se_p)


def test_smallest_nonzero_time_is_next_to_the_tail_sector(small_inspection_solution):
    cfg, grid, chain, sol = small_inspection_solution
    tmin, cells = smallest_nonzero(sol.time.V, ~chain.terminal, grid)
    assert 0 < tmin < np.min(sol.time.V[2:])  # taken on the second row
    r1 = grid.axes[0].coords()[1]
    for r, phi, alpha in cells:
        assert abs(r - r1) < 1e-12
        assert abs(phi) <= cfg.model.tail.phi_max + 1e-9 and abs(alpha) <= cfg.model.tail.alpha_max + 1e-9


def test_time_and_value_solves_converged(small_inspection_solution):
    _, _, _, sol = small_inspection_solution
    assert sol.value.stats.converged and sol.time.stats.converged
    assert np.all(sol.hazard > -1e-4)  # V >= T up to the tolerance of the two solves


@pytest.mark.slow
def test_mirror_half_solve_gives_the_whole_grids_tables_and_its_chains_expected_time():
    """The 3-axis line kernels with mirror ends (phi cut to [-pi, 0], alpha negated across its
    ends): the table solved on the half (20 x 13 x 24) and unfolded equals the whole grid's
    (solver.mirror: false) to 1e-9 relative at tol 1e-8 (measured 9e-13), the controls the same
    except on cells that are their own image (phi and alpha each -pi or 0), where u and -u tie;
    and the half's expected times equal a sparse direct solve of the half chain's one-step law
    (chain_law, no kernel in it) to 1e-8 s."""
    import dataclasses

    from conftest import dense_expected_time
    from dubins_nav import config
    from dubins_nav.mca import policy_evaluation
    from dubins_nav.progress import SweepProgress
    from conftest import ROOT

    cfg, _ = config.load(ROOT / "configs/ch9_inspection.yaml", ["grid.r.points=20", "grid.phi.step=15*deg",
                                                                "grid.alpha.step=15*deg", "solver.tol=1e-8"])
    g = inspection.grid(cfg)
    m = inspection.mirror(cfg, g)
    half = inspection.solve(cfg, SweepProgress(quiet=True))
    whole = inspection.solve(dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, mirror=False)),
                             SweepProgress(quiet=True))
    a, b = half.groups["/"], whole.groups["/"]
    assert half.solver["/"]["value"]["method"].endswith("+mirror")
    for name in ("value", "time", "hazard"):
        assert np.max(np.abs(a[name] - b[name]) / np.maximum(np.abs(b[name]), 1.0)) < 1e-9, name
    differ = a["control"] != b["control"]
    own = np.zeros(g.shape, dtype=bool)
    for j1 in (0, g.shape[1] // 2):
        for j2 in (0, g.shape[2] // 2):
            own[:, j1, j2] = True
    assert differ.any() and np.all(own[differ]) and np.all(a["control"][differ] == -b["control"][differ])
    # the half chain alone: the kernel's evaluation against the direct solve of its law
    h = m.half(g)
    ch = m.mark(inspection.chain(cfg, h)).time_chain()
    controls = np.array(cfg.model.controls)
    policy = np.abs(a["control"][:, :h.shape[1], :, None] - controls).argmin(axis=-1).astype(np.int8)
    T = policy_evaluation(ch, policy, 1e-11, 200_000, method="line").V.ravel()
    T_dense = dense_expected_time(ch, policy)
    free = ~ch.terminal.ravel()
    assert np.abs(T[free] - T_dense[free]).max() < 1e-8
