"""The obstacles scenario's compiled flight (``sim.obstacles.loop.fly`` over ``compiled.fly_steps``)
against the Python loop kept as its reference (``sim.obstacles.reference.fly``): the same seed
gives the same summary row, run.json meta and recorded series, to the bits and the Python types,
on the shipped configs (Figs. 5.5, 5.6, 8.4, the section 8.7 study; small runs) with their tables
solved here at the paper's resolution; and the compiled pieces: numpy's pairwise sum, the
selection of ``control.composition.compose``, the noise drawn in chunks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dubins_nav import config, sim
from dubins_nav.sim import obstacles as ob
from dubins_nav.sim.montecarlo import run_one, run_seeds

ROOT = Path(__file__).resolve().parents[1]
TABLES = {5: ("ch5_waypoint", "ch5_obstacle"), 8: ("ch8_waypoint_wind", "ch8_obstacle_safe")}


@pytest.fixture(scope="module")
def tabs(tmp_path_factory):
    """{name: path} of the four planar tables of chapters 5 and 8, solved from configs/ (seconds)."""
    from dubins_nav import tables
    from dubins_nav.problems import get
    from dubins_nav.progress import SweepProgress

    out = tmp_path_factory.mktemp("planar_loop")
    paths = {}
    for name in TABLES[5] + TABLES[8]:
        cfg, effective = config.load(ROOT / f"configs/{name}.yaml")
        paths[name] = out / f"{name}.h5"
        tables.write(paths[name], get(cfg.problem).solve(cfg, SweepProgress(quiet=True)), effective)
    return paths


def _shipped(tabs, name: str, *sets: str):
    """configs/``name``.yaml on the tables solved here, with ``sets`` (``--set`` overrides)."""
    chapter = 5 if name.startswith("ch5") else 8
    wp, obs = TABLES[chapter]
    cfg, _ = config.load_as(ROOT / f"configs/{name}.yaml",
                            [f"waypoint_table={tabs[wp]}", f"obstacle_table={tabs[obs]}", *sets],
                            "scenario", sim.registry(), "obstacles")
    return cfg


def _both(monkeypatch, cfg, seed, record: bool):
    """(reference, compiled) ``RunResult`` of one run: ``obstacles.run`` flying the Python loop,
    then the compiled one (the scenario's own)."""
    from dubins_nav.sim.obstacles import reference

    def python_fly(cfg, s, X, W, O, noise, *args, **kw):  # the reference draws from the noise's seed
        return reference.fly(cfg, s, X, W, O, noise.seed, *args, **kw)

    with monkeypatch.context() as m:
        m.setattr(ob, "fly", python_fly)
        a = ob.run(cfg, seed, record)
    return a, ob.run(cfg, seed, record)


def _same(x, y) -> bool:
    """Equal to the bits and of the same type (NaN equal to NaN)."""
    if type(x) is not type(y):
        return False
    if isinstance(x, float):
        return (math.isnan(x) and math.isnan(y)) or (x == y and math.copysign(1.0, x) == math.copysign(1.0, y))
    return x == y


def _assert_same_rows(a: dict, b: dict, what: str) -> None:
    assert list(a) == list(b), what
    bad = {k: (a[k], b[k]) for k in a if not _same(a[k], b[k])}
    assert not bad, (what, bad)


def _assert_same_run(a, b) -> None:
    _assert_same_rows(a.summary, b.summary, "summary")
    assert a.meta == b.meta
    assert (a.series is None) == (b.series is None)
    if a.series is not None:
        assert len(a.series.rows) == len(b.series.rows)
        for i, (x, y) in enumerate(zip(a.series.rows, b.series.rows)):
            _assert_same_rows(x, y, f"series row {i}")


# the single-run figures, recorded: (config, overrides, seeds, the outcome each run must have)
FIGURES = {
    "fig-5.5": ("ch5_fig5.5", [], 2, "reached"),
    "fig-5.5-text": ("ch5_fig5.5", ["form=text"], 1, "reached"),
    "fig-5.6": ("ch5_fig5.6", ["timing.max_time=60"], 1, "timeout"),
    "fig-8.4": ("ch8_fig8.4", ["timing.max_time=100"], 2, None),
    "fig-8.4-hazard": ("ch8_fig8.4", ["obstacle_value=hazard", "timing.max_time=100"], 1, None),
    "fig-8.4-waypoint-only": ("ch8_fig8.4", ["controller=waypoint"], 1, "collided"),
    "fig-8.4-no-control": ("ch8_fig8.4", ["controller=none"], 1, "collided"),
}


@pytest.mark.parametrize("case", list(FIGURES))
def test_recorded_figure_run_is_the_python_run(tabs, monkeypatch, case):
    name, sets, runs, outcome = FIGURES[case]
    cfg = _shipped(tabs, name, *sets)
    for seed in run_seeds(3, runs):
        a, b = _both(monkeypatch, cfg, seed, record=True)
        _assert_same_run(a, b)
        assert outcome is None or b.summary["outcome"] == outcome
        assert len(b.series.rows) == (b.summary["steps"] + 1) * (2 + len(cfg.obstacles))


# the section 8.7 study and its variants (the Makefile's fig-8.5 and fig-8.5-hazard, and the
# options the study config names), unrecorded as a study runs them: (overrides, seeds, record)
STUDIES = {
    "N400": (["random.count=400"], 4, False),
    "N100-hazard": (["random.count=100", "obstacle_value=hazard"], 4, False),
    "N200-text-matched": (["random.count=200", "form=text", "reference.horizon=matched",
                           "timing.max_time=150"], 3, False),
    "N200-buffer50-max_time": (["random.count=200", "buffer=50", "reference.horizon=max_time",
                                "timing.max_time=60"], 3, False),
    "N200-waypoint-only": (["random.count=200", "controller=waypoint"], 4, False),
    "N400-culling-none": (["random.count=400", "culling=none", "timing.max_time=40"], 2, False),
    "N400-culling-kdtree": (["random.count=400", "culling=kdtree", "timing.max_time=40"], 2, False),
    "N300-no-clear-start": (["random.count=300", "random.clear_start=false", "timing.max_time=40"], 4, False),
    "N0": (["random.count=0", "timing.max_time=100"], 2, False),
    "N60-small-area-recorded": (["random.count=60", "random.area.x=[-2, 2]", "random.area.y=[-2, 2]",
                                 "timing.max_time=60", "record_obstacles=20"], 3, True),
}


def test_study_runs_are_the_python_runs(tabs, monkeypatch):
    """Every variant's runs the same to the bits, and between them every outcome of the flight
    and of the reference, and fallback decisions."""
    seen = set()
    for sets, runs, record in STUDIES.values():
        cfg = _shipped(tabs, "ch8_study", *sets)
        for seed in run_seeds(7, runs):
            a, b = _both(monkeypatch, cfg, seed, record)
            _assert_same_run(a, b)
            r = b.summary
            seen |= {r["outcome"], f"reference {r['reference_outcome']}"}
            if r["fallbacks"]:
                seen.add("fallback")
    assert seen >= {"reached", "collided", "timeout", "reference collided", "reference timeout", "fallback"}, seen


def test_recorded_run_is_the_study_run(tabs):
    """A recorded run ends as the study's row (``montecarlo.run_one``), the noise drawn alike."""
    cfg = _shipped(tabs, "ch8_study", "random.count=100", "timing.max_time=80")
    for k, seed in enumerate(run_seeds(9, 3)):
        row = run_one(cfg, k, seed)
        rec = ob.run(cfg, seed, record=True).summary
        _assert_same_rows({key: v for key, v in row.items() if key != "run"}, rec, f"run {k}")


def test_noise_chunks_are_the_per_step_draws():
    """``loop.Noise`` in chunks: the normals the Python loop draws step by step from the same seed
    (obstacles (N, 2), waypoint (2,), wind (2,)), with chunk sizes that do not divide the steps."""
    from dubins_nav.sim.obstacles.loop import Noise

    for n in (0, 3, 500):
        seed = np.random.SeedSequence(5)
        noise = Noise(seed, n)
        rng = np.random.default_rng(seed)
        steps = 3 * noise.steps + 5
        got = np.concatenate([noise.chunk(c) for c in range(4)])[:steps]
        want = np.array([np.concatenate([rng.standard_normal((n, 2)).ravel(), rng.standard_normal(2),
                                         rng.standard_normal(2)]) for _ in range(steps)])
        assert np.array_equal(got, want)
        assert noise.chunk(1) is noise.chunk(1)  # drawn once, read by every flight


def test_row_sum_is_numpy_sum_to_the_bits():
    """The compiled sum is ``np.sum`` of a row, bit for bit and sign of zero, short rows, the
    8-accumulator blocks and the halves beyond 128 (numpy's pairwise summation)."""
    from dubins_nav.sim.obstacles.compiled import row_sum

    rng = np.random.default_rng(0)
    for k in list(range(0, 140)) + [255, 256, 257, 1000, 1025, 40_001]:
        a = rng.standard_normal((3, k)) * 10.0 ** rng.uniform(-6, 6, (3, k))
        a[1, ::3] = 0.0
        a[2] = -0.0 if k % 2 else a[2]
        for x, want in zip(a, a.sum(axis=1)):
            got = row_sum(x)
            assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), k


def test_compiled_selection_is_compose():
    """``compiled.compose`` picks what ``control.composition.compose`` picks, with the same cost
    bits and fallback flag: ties, infeasible candidates, no obstacle, the fallback's ties."""
    from dubins_nav.control import composition
    from dubins_nav.sim.obstacles import compiled

    rng = np.random.default_rng(4)
    fallbacks = 0
    for trial in range(3000):
        n_u, k = int(rng.integers(1, 12)), int(rng.integers(0, 20))
        u = np.linspace(-0.5, 0.5, n_u)
        pick = (lambda shape: rng.choice([0.0, 1.0, 2.0, 5.0, 1000.0], size=shape)) if trial % 2 else (
            lambda shape: rng.uniform(-5.0, 2000.0, shape))
        w = composition.Terms(pick((n_u, 1)), pick((n_u, 1)), pick(1))
        o = composition.Terms(pick((n_u, k)), pick((n_u, k)), pick(k))
        buffer = None if trial % 3 == 0 else float(rng.choice([2.0, 1000.0, 1500.0]))
        for form in composition.FORMS:
            want = composition.compose(u, w, o if k else None, form, buffer)
            cost = np.empty(n_u)
            key = "gen" if form == "consistent" else "hat"
            idx, fell = compiled.compose(getattr(w, key), getattr(o, key), o.hat, k, buffer is not None,
                                         buffer if buffer is not None else 0.0, cost)
            assert (idx, fell) == (want.index, want.fallback), (trial, form)
            assert np.array_equal(cost, want.cost)
            fallbacks += fell
    assert fallbacks > 100
