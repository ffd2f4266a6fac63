"""The chapter 5/8 waypoint tables against the closed-form Dubins minimum time to a point.

The deterministic table is the feedback (5.15) simulated with sample time dt until r_w <= R_min;
``dubins.entry_time`` is the exact time at which the exact optimal path first comes within R_min.
The sampled feedback records the first sample inside (at most one dt late) and switches from the
C to the S arc at the first sample past the switching curve (one dt late, costing a few dt of
re-planning), so the implied bound is 0 <= T_table - T_entry <= 5 dt, first order in dt.
"""

import math

import numpy as np
import pytest

from conftest import ROOT
from dubins_nav import config
from dubins_nav.problems import dubins, waypoint
from dubins_nav.progress import SweepProgress

V, UMAX = 0.1, 0.5
RHO = V / UMAX
SMALL = ["grid.r.points=41", "grid.phi.step=10*deg"]


def _table(name, extra):
    cfg, _ = config.load(ROOT / f"configs/{name}.yaml", SMALL + list(extra))
    data = waypoint.solve(cfg, SweepProgress(quiet=True))
    return cfg, waypoint.grid(cfg), data


def test_closed_form_special_cases():
    """Straight ahead: r/v; a point on the turning circle at central angle a: the arc rho a / v;
    behind at distance 2 rho: half a turn; mirror symmetry in phi."""
    assert dubins.min_time(0.7, 0.0, V, UMAX) == pytest.approx(7.0, abs=1e-12)
    for a in (0.3, 1.0, 2.5):
        r, phi = 2 * RHO * math.sin(a / 2), a / 2  # chord and bearing of the arc a
        assert dubins.min_time(r, phi, V, UMAX) == pytest.approx(RHO * a / V, rel=1e-9)
    assert dubins.min_time(2 * RHO, math.pi / 2, V, UMAX) == pytest.approx(RHO * math.pi / V, rel=1e-9)
    r = np.linspace(0.05, 1.5, 7)
    phi = np.linspace(-3.0, 3.0, 7)
    assert np.allclose(dubins.min_time(r, phi, V, UMAX), dubins.min_time(r, -phi, V, UMAX), atol=1e-12)


def test_closed_form_is_the_time_of_the_feedback():
    """The sampled feedback (5.15) with a tiny step reaches within 1e-4 of the point in the
    closed-form time, over random states in and outside the turning circles."""
    rng = np.random.default_rng(1)
    r, phi = rng.uniform(0.05, 1.0, 200), rng.uniform(-math.pi, math.pi, 200)
    dt = 0.002
    t, ok = dubins.simulate_feedback(r, phi, V, UMAX, 1e-4, dt, 60.0)
    assert ok.all()
    err = t - dubins.min_time(r, phi, V, UMAX)
    assert np.abs(err).max() < 5 * dt + 1e-4 / V, np.abs(err).max()
    assert dubins.inside_turning_circle(r, phi, RHO).sum() > 20  # the CC case is exercised


@pytest.fixture(scope="module")
def deterministic():
    return {dt: _table("ch5_waypoint", [f"model.sample_time={dt}"]) for dt in (0.01, 0.005)}


def test_deterministic_table_against_closed_form(deterministic):
    """Over the whole 41 x 36 grid: 0 <= T_table - T_entry <= 5 dt, mean error below dt, and the
    max error shrinks at least 1.5x when dt halves (first order)."""
    worst = {}
    for dt, (cfg, grid, data) in deterministic.items():
        r, phi = grid.mesh()
        T = data.groups["/"]["time"]
        Te = dubins.entry_time(r, phi, V, UMAX, cfg.grid.r.lo)
        err = T - Te
        print(f"dt={dt}: max |err| {np.abs(err).max():.4f} s, mean {np.abs(err).mean():.5f} s")
        assert err.min() > -1e-4 and err.max() <= 5 * dt, (err.min(), err.max())
        assert np.abs(err).mean() < dt
        worst[dt] = np.abs(err).max()
    assert worst[0.01] > 1.5 * worst[0.005]


def test_deterministic_control_is_the_feedback_regions(deterministic):
    """The stored control is (5.15): +u_max on S_+ and C_+, -u_max on S_- and C_-, 0 on S_0."""
    cfg, grid, data = deterministic[0.01]
    r, phi = grid.mesh()
    u = data.groups["/"]["control"]
    inside = r < 2 * RHO * np.sin(np.abs(phi))
    left, right = phi > 1e-12, phi < -1e-12
    assert np.all(u[left & ~inside] == UMAX) and np.all(u[left & inside] == -UMAX)
    assert np.all(u[right & ~inside] == -UMAX) and np.all(u[right & inside] == UMAX)
    assert np.all(u[np.abs(phi) < 1e-12] == 0)


def _mod2pi(a):
    return a % (2 * math.pi)


def dubins_fixed_heading(x, y, heading, rho):
    """Shortest Dubins path length from (0, 0, 0) to (x, y, heading): the minimum over the six
    words LSL, RSR, LSR, RSL, RLR, LRL (Shkel and Lumelsky's normalised formulas, as in A. Walker's
    `dubins` C library), written here independently of dubins_nav."""
    D = math.hypot(x, y)
    d = D / rho
    th = math.atan2(y, x) if D > 0 else 0.0
    a, b = _mod2pi(-th), _mod2pi(heading - th)
    sa, sb, ca, cb, cab = math.sin(a), math.sin(b), math.cos(a), math.cos(b), math.cos(a - b)
    out = []
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)  # LSL
    if p2 >= 0:
        t1 = math.atan2(cb - ca, d + sa - sb)
        out.append(_mod2pi(-a + t1) + math.sqrt(p2) + _mod2pi(b - t1))
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)  # RSR
    if p2 >= 0:
        t1 = math.atan2(ca - cb, d - sa + sb)
        out.append(_mod2pi(a - t1) + math.sqrt(p2) + _mod2pi(-b + t1))
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)  # LSR
    if p2 >= 0:
        p = math.sqrt(p2)
        t2 = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        out.append(_mod2pi(-a + t2) + p + _mod2pi(-_mod2pi(b) + t2))
    p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)  # RSL
    if p2 >= 0:
        p = math.sqrt(p2)
        t2 = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        out.append(_mod2pi(a - t2) + p + _mod2pi(b - t2))
    c = (6.0 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8.0  # RLR
    if abs(c) <= 1:
        ph = math.atan2(ca - cb, d - sa + sb)
        p = _mod2pi(2 * math.pi - math.acos(c))
        t = _mod2pi(a - ph + _mod2pi(p / 2))
        out.append(t + p + _mod2pi(a - b - t + _mod2pi(p)))
    c = (6.0 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8.0  # LRL
    if abs(c) <= 1:
        ph = math.atan2(ca - cb, d + sa - sb)
        p = _mod2pi(2 * math.pi - math.acos(c))
        t = _mod2pi(-a - ph + p / 2)
        out.append(t + p + _mod2pi(_mod2pi(b) - a - t + _mod2pi(p)))
    return rho * min(out)


def test_fixed_heading_dubins_over_sampled_headings_brackets_the_closed_form():
    """Free terminal heading relaxes the fixed-heading problem: the minimum over 360 sampled
    headings of the shortest Dubins path (independent six-word formulas) is never shorter than
    the closed form, and exceeds it by at most 1 mm (headings 1 degree apart: the sampled heading
    nearest the optimal path's final one is within 0.5 degree, and the length is flat there)."""
    rng = np.random.default_rng(2)
    gaps = []
    for r, phi in zip(rng.uniform(0.05, 1.5, 150), rng.uniform(-math.pi, math.pi, 150)):
        x, y = r * math.cos(phi), r * math.sin(phi)
        best = min(dubins_fixed_heading(x, y, h, RHO) for h in np.linspace(-math.pi, math.pi, 360, endpoint=False))
        mine = dubins.path_length(r, phi, RHO)
        gaps.append(best - mine)
        assert best >= mine - 1e-9, (r, phi, best, mine)
        assert best <= mine + 1e-3, (r, phi, best, mine)
    print(f"min over headings - closed form: max {max(gaps):.2e} m, mean {np.mean(gaps):.2e} m")


def test_published_dubins_planner_is_never_shorter():
    """With an independent, published implementation of the six Dubins words (easydubins, in the
    test extra): the minimum over 72 terminal headings of its shortest path is never shorter than
    the closed form (a free terminal heading is a relaxation), and exceeds it by at most 1 cm (72
    headings 5 degrees apart)."""
    from easydubins.dubin_path import dubins_path

    rng = np.random.default_rng(2)
    for r, phi in zip(rng.uniform(0.05, 1.5, 100), rng.uniform(-math.pi, math.pi, 100)):
        x, y = r * math.cos(phi), r * math.sin(phi)
        best = min(sum(dubins_path((0.0, 0.0, 0.0), (x, y, h), RHO)[1])
                   for h in np.linspace(-math.pi, math.pi, 72, endpoint=False))
        mine = dubins.path_length(r, phi, RHO)
        assert mine - 1e-9 <= best <= mine + 1e-2, (r, phi, best, mine)


@pytest.fixture(scope="module")
def windy():
    out = {}
    for s in (0.0, 0.0025, 0.005, 0.01):
        cfg, grid, data = _table("ch8_waypoint_wind", [f"model.sigma_w={s}", "solver.tol=1e-9",
                                                       "solver.coarse_levels=0"])
        assert all(st["converged"] for st in data.solver["/"].values())
        out[s] = data.groups["/"]["time"]
    return grid, out


def test_wind_table_tends_to_the_noiseless_chain(windy):
    """sup |V_sigma - V_0| -> 0 as sigma -> 0, at least 3x smaller per halving (the wind enters
    as sigma^2: drift sigma^2/(2r), variances sigma^2, sigma^2/r^2)."""
    _, V = windy
    sup = {s: float(np.abs(V[s] - V[0.0]).max()) for s in (0.0025, 0.005, 0.01)}
    print("sup |V_sigma - V_0|:", sup)
    assert sup[0.01] > 3 * sup[0.005] > 9 * sup[0.0025]
    assert sup[0.0025] < 0.05


def test_noiseless_chain_against_deterministic_table(windy, deterministic):
    """The sigma = 0 chain solves the minimum time to the disc r_w <= R_min, the deterministic
    table times the point-optimal feedback to it: away from the disc (r >= 0.6, where the two
    targets differ by about rho asin(R_min/r)/v) they agree within 2% on average and 8% at worst;
    near it the disc can be much quicker (up to ~12 s: the feedback loops round for a point
    inside its turning circle that a straight line would pass within R_min of)."""
    grid, V = windy
    _, _, data = deterministic[0.01]
    T = data.groups["/"]["time"]
    r, _ = grid.mesh()
    far = r >= 0.6
    rel = np.abs(V[0.0] - T)[far] / T[far]
    print(f"r >= 0.6: mean rel {rel.mean():.4f}, max rel {rel.max():.4f}")
    assert rel.mean() < 0.02 and rel.max() < 0.08


def test_cli_solves_the_demo_waypoint_tables(tmp_path, cli_here):
    # in this process (run_cli): tests/test_cli.py runs the real entry point
    from conftest import colormap_index, colour_fraction, png_pixels
    from dubins_nav.plots.planar import project
    from dubins_nav.tables import Table

    for model in ("deterministic", "wind"):
        out = tmp_path / f"w_{model}.h5"
        extra = [] if model == "deterministic" else ["--set", "model.model=wind", "--set", "model.sigma_w=0.001"]
        res = cli_here("solve", "waypoint", str(ROOT / "configs/demo/waypoint.yaml"), "-o", str(out), "-q",
                       "--threads", "1", *extra)
        assert res.returncode == 0, res.stderr
        t = Table(out)
        assert t.problem == "waypoint"
        T = np.asarray(t.array("time"))
        assert T.shape == (41, 36) and np.all(T[0] == 0) and np.all(T[1:] > 0) and np.isfinite(T).all()
    det = Table(tmp_path / "w_deterministic.h5")
    for args, png, dataset in ((["control-regions"], "f52.png", "control"),
                               (["planar-map", "--dataset", "time"], "f53.png", "time")):
        res = cli_here("figures", args[0], str(tmp_path / "w_deterministic.h5"), *args[1:], "-o", str(tmp_path / png))
        assert res.returncode == 0, res.stderr
        # the CSV beside the figure: the table projected onto the plane, point for point
        rows = np.loadtxt(tmp_path / png.replace(".png", ".csv"), delimiter=",", skiprows=1)
        X, Y, V = project(det.grid, det.array(dataset))
        assert rows.shape == (X.size, 5)
        assert np.allclose(rows[:, 0], X.ravel()) and np.allclose(rows[:, 1], Y.ravel())
        assert np.array_equal(np.isnan(rows[:, 4]), np.isnan(V.ravel()))
        assert np.allclose(rows[:, 4][~np.isnan(V.ravel())], V[~np.isnan(V)])
        img = png_pixels(tmp_path / png)
        if dataset == "control":
            # Fig. 5.2: -u_max in blue and +u_max in orange, mirror images of each other (about
            # as many of each), their shares of the coloured pixels those of the CSV's cells
            blue, orange = colour_fraction(img, "tab:blue"), colour_fraction(img, "tab:orange")
            u = rows[:, 4][np.isfinite(rows[:, 4])]
            assert blue > 0.05 and orange > 0.05 and abs(blue - orange) < 0.1 * max(blue, orange), (blue, orange)
            share = np.mean(u > 0) / (np.mean(u > 0) + np.mean(u < 0))
            assert abs(orange / (blue + orange) - share) < 0.02, (orange / (blue + orange), share)
        else:
            # the time map: a disc of viridis, short times (the dark end) beside the waypoint only
            idx = colormap_index(img, "viridis")
            assert np.isfinite(idx).mean() > 0.15
            assert np.nanmean(idx) > 0.25 and np.nanmean(idx < 0.1) < 0.1
