"""The one compiled one-step law (mca.law) is the chain the solver builds, and the one compiled
lookup (lookup.py) is the naive multilinear/nearest lookup and grid.Grid.lookup to the last bit."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from dubins_nav import config, lookup
from dubins_nav.grid import Axis, Grid
from dubins_nav.mca import chain_law, law
from dubins_nav.problems import get

ROOT = Path(__file__).resolve().parents[1]

# (problem, demo config overrides making the grid small, chain builder)
CASES = [
    ("waypoint", ["grid.r.points=9", "grid.phi.step=45*deg", "model.model=wind"], None),
    ("obstacle", ["grid.r.points=9", "grid.phi.step=45*deg", "model.model=hazard"], None),
    ("obstacle", ["grid.r.points=9", "grid.phi.step=45*deg", "model.model=safe"], None),
    ("inspection", ["grid.r.points=7", "grid.phi.step=60*deg", "grid.alpha.step=60*deg"], None),
    ("tailchase", ["grid.r.points=7", "grid.phi.step=60*deg", "grid.alpha.step=60*deg"], "red"),
    ("navigation", ["grid.r_w.points=6", "grid.phi_w.step=60*deg", "grid.r_o.points=6", "grid.phi_o.step=60*deg"],
     None),
    ("tracking", ["grid.r_T.points=6", "grid.phi_T.points=6", "grid.r_o.points=6", "grid.phi_o.points=6"],
     None),
]


def _problem(name, sets, group):
    cfg, _ = config.load(ROOT / f"configs/demo/{name}.yaml", sets)
    module = get(name)
    grid = module.grid(cfg)
    if group is None:
        return grid, module.chain(cfg, grid), module.local_model(cfg)
    return grid, module.role_chain(cfg, grid, group), module.local_model(cfg, group)


@pytest.mark.parametrize("name, sets, group", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_one_step_law_is_the_chain_the_solver_builds(name, sets, group):
    """At 60 sampled cells and every control, the compiled law evaluated from the problem's
    local_model gives the chain's targets exactly, its rates and probabilities to 1e-14 relative
    and its dt to 1e-14 relative; the model's ends, running cost, discount and controls are the
    chain's. 2-D (waypoint, obstacle hazard/safe), 3-D (inspection, tailchase), 4-D (navigation,
    tracking)."""
    grid, ch, lm = _problem(name, sets, group)
    d = len(grid.axes)
    assert lm.rank == d and np.allclose(ch.controls, lm.controls) and ch.beta == lm.beta
    lo_mode, hi_mode, lo_value, hi_value = lm.end_codes()
    assert (lo_mode == ch.lo_mode).all() and (hi_mode == ch.hi_mode).all()
    assert (lo_value == ch.lo_value).all() and (hi_value == ch.hi_value).all()
    _, step, n, _ = lookup.axes_arrays(grid)
    rng = np.random.default_rng(5)
    cells = rng.choice(grid.size, size=60, replace=False)
    cells[:2] = (0, grid.size - 1)  # both corners: every end is exercised
    coords = [ax.coords() for ax in grid.axes]
    targets, p, lam = np.empty(2 * d, dtype=np.int64), np.empty(2 * d), np.empty(2 * d)
    checked = 0
    for k, u in enumerate(ch.controls):
        ref_t, ref_p, ref_dt = chain_law(ch, np.full(grid.shape, k))
        for c in cells:
            idx = np.array(np.unravel_index(c, grid.shape), dtype=np.int64)
            x = tuple(np.array(coords[a][idx[a]]) for a in range(d))
            b, s = lm.drift_at(x, u)
            b, s = np.array([float(v) for v in b]), np.array([float(v) for v in s])
            dt = law.one_step(idx, b, s, step, n, lo_mode, hi_mode, targets, p)
            q = law.law_rates(b, s, step, lam)
            rates = np.array([ch.rates[(c // ch.block_div[ch.block_of_axis[a]]) % ch.block_mod[ch.block_of_axis[a]],
                                       k, a, side] for a in range(d) for side in (0, 1)])
            assert (targets == ref_t[c]).all()
            np.testing.assert_allclose(lam, rates, rtol=1e-14, atol=0)
            np.testing.assert_allclose(p, ref_p[c], rtol=1e-14, atol=1e-300)
            np.testing.assert_allclose(dt, ref_dt[c], rtol=1e-14)
            assert math.isclose(q, 1.0 / ref_dt[c], rel_tol=1e-14)
            cost = sum(ch.cost[(c // ch.block_div[b_]) % ch.block_mod[b_], k, b_] for b_ in range(len(ch.block_div)))
            assert math.isclose(float(lm.running_cost(x)), cost, rel_tol=1e-14, abs_tol=1e-300)
            checked += 1
    assert checked == 60 * len(ch.controls)


def _naive_lookup(values, axes, x, linear):
    """A plain reference: per axis the nearest index or the two neighbours and the weight, then a
    sum over every corner; periodic axes wrap modulo n, the others clamp to the end points."""
    per_axis = []
    for a, xa in zip(axes, x):
        t = (xa - a.lo) / a.step
        if not linear:
            i = int(np.rint(t))
            per_axis.append([(i % a.n if a.periodic else min(max(i, 0), a.n - 1), 1.0)])
            continue
        if a.periodic:
            i0 = math.floor(t)
            w = t - i0
            per_axis.append([(i0 % a.n, 1.0 - w), ((i0 + 1) % a.n, w)])
        else:
            t = min(max(t, 0.0), a.n - 1.0)
            i0 = min(math.floor(t), max(a.n - 2, 0))
            w = t - i0
            per_axis.append([(i0, 1.0 - w), (min(i0 + 1, a.n - 1), w)])
    out = 0.0
    for combo in itertools.product(*per_axis):
        out += math.prod(w for _, w in combo) * values[tuple(i for i, _ in combo)]
    return out


@pytest.mark.parametrize("rank", [1, 2, 3, 4])
def test_compiled_lookup_is_the_naive_lookup_and_grid_lookup(rank):
    """On random grids of rank 1-4 (periodic and clamped axes, one with a single point), at
    points inside, beyond both ends and several periods around: nearest and linear agree with the
    naive reference to 1e-12 and with Grid.lookup exactly (the same bits)."""
    rng = np.random.default_rng(rank)
    axes = []
    for k in range(rank):
        if k % 2:
            axes.append(Axis.angle(f"a{k}", int(rng.integers(3, 9))))
        else:
            axes.append(Axis.span(f"r{k}", 0.1, 2.0, 1 if (rank == 3 and k == 2) else int(rng.integers(2, 8))))
    grid = Grid(tuple(axes))
    V = rng.normal(size=grid.shape)
    pts = np.column_stack([rng.uniform(-0.5, 2.6, 300) if not a.periodic else rng.uniform(-9.0, 9.0, 300)
                           for a in axes])
    pts[:3] = [[a.lo + a.step * j for a in axes] for j in (0, 1, 2)]  # exactly on grid points
    lo, step, n, periodic = lookup.axes_arrays(grid)
    for method in ("nearest", "linear"):
        linear = method == "linear"
        got = lookup.values_at(V.ravel(), pts, lo, step, n, periodic, linear)
        ref = np.array([_naive_lookup(V, axes, p, linear) for p in pts])
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
        assert (got == grid.lookup(V, pts, method)).all(), method


def test_periodic_lookup_wraps_whole_periods():
    """A point shifted by whole periods on every periodic axis reads the same value (wrapping,
    not clamping), to 1e-12 (the shift itself rounds)."""
    grid = Grid((Axis.span("r", 0.0, 1.0, 5), Axis.angle("phi", 8), Axis.angle("alpha", 6)))
    V = np.random.default_rng(0).normal(size=grid.shape)
    lo, step, n, periodic = lookup.axes_arrays(grid)
    p = np.array([[0.37, 0.3, -2.0]])
    q = p + np.array([[0.0, 4 * math.pi, -6 * math.pi]])
    for linear in (False, True):
        a = lookup.values_at(V.ravel(), p, lo, step, n, periodic, linear)
        b = lookup.values_at(V.ravel(), q, lo, step, n, periodic, linear)
        assert abs(a[0] - b[0]) < 1e-12
