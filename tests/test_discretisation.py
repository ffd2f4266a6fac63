"""The discretisation estimate every solve with a coarse-to-fine ladder stores
(dubins_nav/discretisation.py): against the closed form on a noiseless table, and against a solve
on a grid twice as fine on a noisy one; the estimate within 3x of the error it estimates."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from dubins_nav import config
from dubins_nav.problems import dubins, waypoint
from dubins_nav.progress import SweepProgress


def _time_table(sigma_w: float, points: int, step_deg: float):
    cfg, _ = config.load(ROOT / "configs/ch8_waypoint_wind.yaml",
                         [f"model.sigma_w={sigma_w}", f"grid.r.points={points}", f"grid.phi.step={step_deg}*deg",
                          "solver.tol=1e-9", "solver.coarse_levels=2"])
    data = waypoint.solve(cfg, SweepProgress(quiet=True))
    g = waypoint.grid(cfg)
    free = g.mesh()[0] > g.axes[0].lo + 1e-9
    return cfg, g, np.asarray(data.groups["/"]["time"], dtype=float), data.solver["/"]["value"], free


@pytest.mark.parametrize("points, step", [(41, 10), (81, 5)])
def test_estimate_on_a_noiseless_table_matches_its_error_against_the_closed_form(points, step):
    """sigma_w = 0: the chain's time to the disc against the closed-form Dubins time along the
    optimal path until within R_min (problems/dubins.py entry_time): the stored median and 95th
    percentile within 3x of the actual ones (measured 0.83x / 0.47x at 41 points, 0.94x / 0.29x at
    81: the actual p95 holds the cells beside the disc, where a point-optimal path is not the
    quickest way into the disc, so it bounds the p95 from above)."""
    cfg, g, T, stats, free = _time_table(0.0, points, step)
    r, phi = g.mesh()
    closed = dubins.entry_time(r, phi, cfg.model.v, cfg.model.u_max, g.axes[0].lo)
    err = np.abs(T - closed)[free]
    ratio = stats["discretisation_median"] / np.median(err)
    assert 1 / 3 < ratio < 3, ratio
    assert stats["discretisation_p95"] < 3 * np.percentile(err, 95)
    assert stats["discretisation_order"] == 1.0 and np.isfinite(stats["discretisation_order_observed"])
    assert stats["discretisation_median"] <= stats["discretisation_p95"] <= stats["discretisation_max"]


def test_estimate_on_a_noisy_table_matches_a_solve_twice_as_fine():
    """sigma_w = 0.01: the 41-point table's estimate against twice its difference from the
    81-point table at the shared nodes (the first-order extrapolation of the error), median and
    95th percentile within 3x (measured 0.91x and 1.17x)."""
    _, _, T41, stats, free = _time_table(0.01, 41, 10)
    _, _, T81, _, _ = _time_table(0.01, 81, 5)
    err = 2 * np.abs(T41 - T81[::2, ::2])[free]
    for key, actual in (("discretisation_median", np.median(err)), ("discretisation_p95", np.percentile(err, 95))):
        assert 1 / 3 < stats[key] / actual < 3, (key, stats[key], actual)


def test_a_solve_without_a_coarser_grid_stores_no_estimate():
    cfg, _ = config.load(ROOT / "configs/ch8_waypoint_wind.yaml",
                         ["grid.r.points=21", "grid.phi.step=20*deg", "solver.coarse_levels=0"])
    stats = waypoint.solve(cfg, SweepProgress(quiet=True)).solver["/"]["value"]
    assert not any(k.startswith("discretisation") for k in stats)
