import math

import numpy as np

from dubins_nav.grid import Axis, Grid


def test_periodic_axis_wraps_coordinates_and_nearest_index():
    ax = Axis.angle("phi", 72)
    assert ax.lo == -math.pi and abs(ax.step - 5 * math.pi / 180) < 1e-15
    assert abs(ax.wrap(math.pi) - (-math.pi)) < 1e-12
    assert abs(ax.wrap(3 * math.pi + 0.1) - (-math.pi + 0.1)) < 1e-12
    # pi - step/4 is nearer to pi (== -pi, index 0) than to the last point
    assert ax.nearest(math.pi - ax.step / 4) == 0
    assert ax.nearest(-math.pi - ax.step) == 71


def test_nonperiodic_axis_clamps():
    ax = Axis.span("r", 0.05, 2.04, 100)
    assert abs(ax.step - 1.99 / 99) < 1e-15 and abs(ax.hi - 2.04) < 1e-12
    assert ax.nearest(-5.0) == 0 and ax.nearest(99.0) == 99


def test_multilinear_lookup_is_exact_for_affine_functions():
    g = Grid((Axis.span("x", 0.0, 1.0, 11), Axis.span("y", -1.0, 1.0, 9)))
    X, Y = g.mesh()
    F = 2.0 * X - 3.0 * Y + 0.5
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0, 1, 50), rng.uniform(-1, 1, 50)])
    got = g.lookup(F, pts, method="linear")
    assert np.max(np.abs(got - (2 * pts[:, 0] - 3 * pts[:, 1] + 0.5))) < 1e-12


def test_linear_lookup_wraps_across_the_periodic_seam():
    g = Grid((Axis.angle("phi", 8),))
    F = np.arange(8.0)  # value 7 at the last point, 0 at -pi
    half_way = g.axes[0].lo + 7.5 * g.axes[0].step  # between the last point and -pi + period
    assert abs(g.lookup(F, np.array([[half_way]]), method="linear")[0] - 3.5) < 1e-12


def test_resample_from_coarse_grid_reproduces_affine_field():
    fine = Grid((Axis.span("r", 0.0, 2.0, 21),))
    coarse = Grid((Axis.span("r", 0.0, 2.0, 11),))
    v = 3.0 * coarse.axes[0].coords()
    assert np.max(np.abs(fine.resample(v, coarse) - 3.0 * fine.axes[0].coords())) < 1e-12


def test_resample_axis_by_axis_equals_pointwise_multilinear_lookup():
    """The mesh-free resample (one axis after another) gives what ``lookup(..., "linear")`` at every
    fine point gives, on a 4-D grid with periodic and clamped axes, to rounding (1e-14)."""
    from dubins_nav.pipeline import coarsen

    fine = Grid((Axis.span("r_w", 0.05, 2.04, 21), Axis.angle("phi_w", 16),
                 Axis.span("r_o", 0.05, 2.04, 11), Axis.angle("phi_o", 18)))
    coarse = coarsen(fine)
    assert coarse.shape == (11, 8, 6, 9)
    v = np.random.default_rng(3).random(coarse.shape)
    naive = coarse.lookup(v, np.stack(fine.mesh(), axis=-1), method="linear")
    assert np.max(np.abs(fine.resample(v, coarse) - naive)) < 1e-14


def test_resample_by_slabs_is_the_whole_resample_to_the_bit(monkeypatch):
    """Grid.resample makes a slab of first-axis rows at a time: with one row a slab it gives the
    same bits as with the whole grid in one slab (the same arithmetic per cell)."""
    import dubins_nav.grid as grid_module
    from dubins_nav.pipeline import coarsen

    fine = Grid((Axis.span("r_w", 0.05, 2.04, 21), Axis.angle("phi_w", 16),
                 Axis.span("r_o", 0.05, 2.04, 11), Axis.angle("phi_o", 18)))
    coarse = coarsen(fine)
    v = np.random.default_rng(4).uniform(0.0, 1e4, coarse.shape)
    whole = fine.resample(v, coarse)
    monkeypatch.setattr(grid_module, "RESAMPLE_SLAB_BYTES", 1)
    assert np.array_equal(fine.resample(v, coarse), whole)
