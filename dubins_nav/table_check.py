"""``dubins-nav tables check``: a table's P (collision probability; for inspection the probability
of ending in the penalty set, H / M) and T (expected time) at chosen
starts against Monte Carlo of the continuous closed loop (``closed_loop``), with 95% intervals
(Wilson for P, Student t for the mean time), written as check.csv and check.png (docs/checks.md).

Orchestration only: the starts, the statistics, the rows and the figure; the paths are flown by
``closed_loop`` (its kernel) through ``sim.montecarlo.run_many`` (seeded streams, workers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import closed_loop as cl

P_BAND = (0.05, 0.95)  # the chosen starts: where the table is uncertain
KIND = "tables check"  # run.json's "scenario" of a check folder


@dataclass(frozen=True)
class Check:
    """One start's row: the state, the table's P and T there (multilinear, exact at grid nodes;
    None where the table has no P), the simulated P (Wilson interval) and mean time (t interval),
    outcome counts."""

    state: tuple[float, ...]
    p_table: float | None
    t_table: float
    collisions: int
    runs: int
    p_sim: float
    p_lo: float
    p_hi: float
    t_sim: float
    t_lo: float
    t_hi: float
    unfinished: int
    ended: dict

    @property
    def p_inside(self) -> bool | None:
        return None if self.p_table is None else bool(self.p_lo - 1e-12 <= self.p_table <= self.p_hi + 1e-12)

    @property
    def t_inside(self) -> bool:
        return bool(self.t_lo - 1e-9 <= self.t_table <= self.t_hi + 1e-9)


def table_at(loop: cl.ClosedLoop, start) -> tuple[float | None, float]:
    """(P, T) of the table at ``start`` by multilinear interpolation (a grid node's own values)."""
    x = np.asarray(start, dtype=float)
    p = None if loop.probability is None else float(loop.grid.lookup(loop.probability, x, "linear"))
    return p, float(loop.grid.lookup(loop.time, x, "linear"))


def choose_starts(loop: cl.ClosedLoop, k: int, seed: int) -> list[tuple[float, ...]]:
    """``k`` grid nodes among the free cells where the table is uncertain (P_BAND; every free
    cell for a table with no P), spread over P: the candidates sorted by P (then by index) are cut
    into k equal slices and one node is drawn from each, reproducibly from ``seed``. Fewer when
    fewer candidates exist; ValueError when none."""
    free = loop.free()
    if loop.probability is not None:
        cand = free & (loop.probability > P_BAND[0]) & (loop.probability < P_BAND[1])
    else:
        cand = free & np.isfinite(loop.time)
    flat = np.flatnonzero(cand)
    if flat.size == 0:
        raise ValueError(f"{loop.source}: no free cell with {P_BAND[0]} < P < {P_BAND[1]}; give the starts "
                         "with --start")
    key = loop.probability.ravel()[flat] if loop.probability is not None else loop.time.ravel()[flat]
    flat = flat[np.lexsort((flat, key))]
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1 << 30,)))  # apart from the paths
    picks = [int(rng.choice(part)) for part in np.array_split(flat, min(k, flat.size))]
    coords = [a.coords() for a in loop.grid.axes]
    return [tuple(float(c[i]) for c, i in zip(coords, np.unravel_index(f, loop.grid.shape))) for f in picks]


def parse_start(text: str, loop: cl.ClosedLoop) -> tuple[float, ...]:
    """A ``--start`` value: the table's state, comma-separated (radians, or degrees with ``deg``,
    e.g. ``1.0,30deg,0.5,-10deg``); ValueError naming what is wrong."""
    names = loop.grid.names
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) != len(names):
        raise ValueError(f"--start {text!r}: expected {len(names)} numbers ({', '.join(names)})")
    out = []
    for name, p, ax in zip(names, parts, loop.grid.axes):
        deg = p.lower().endswith("deg")
        try:
            x = float(p[:-3] if deg else p)
        except ValueError:
            raise ValueError(f"--start {text!r}: {name} = {p!r} is not a number") from None
        x = math.radians(x) if deg else x
        if not math.isfinite(x):
            raise ValueError(f"--start {text!r}: {name} = {p!r} is not finite")
        if not ax.periodic and not (0 < x):
            raise ValueError(f"--start {text!r}: {name} = {p}; expected a distance > 0")
        out.append(float((x + math.pi) % (2 * math.pi) - math.pi) if ax.periodic else x)
    return tuple(out)


def t_interval(x: np.ndarray, level: float = 0.95) -> tuple[float, float, float]:
    """(mean, lo, hi): the mean and its Student t interval (a single value: its own bounds)."""
    from scipy import stats

    m = float(np.mean(x))
    if x.size < 2:
        return m, m, m
    half = float(stats.t.ppf(0.5 + level / 2, x.size - 1)) * float(np.std(x, ddof=1)) / math.sqrt(x.size)
    return m, m - half, m + half


def summarise(loop: cl.ClosedLoop, start, codes: np.ndarray, times: np.ndarray) -> Check:
    """One start's Check from its paths' outcomes and times."""
    from .sim.stats import wilson

    p_table, t_table = table_at(loop, start)
    n, hits = codes.size, int(np.isin(codes, cl.HITS).sum())  # collisions, or P of an inspection
    lo, hi = wilson(hits, n)
    lo, hi = (0.0 if hits == 0 else lo), (1.0 if hits == n else hi)  # exact at the ends
    m, tlo, thi = t_interval(times)
    ended = {cl.OUTCOMES[c]: int((codes == c).sum()) for c in cl.ENDS[loop.mode]}
    return Check(tuple(start), p_table, t_table, hits, n, hits / n, lo, hi, m, tlo, thi,
                 int((codes == cl.RUNNING).sum()), ended)


def run_check(table: Path, starts: list[tuple[float, ...]] | None, k: int, runs: int, seed: int,
              workers: int = 1, dt: float = 0.01, max_time: float = 120.0,
              sigma: float | None = None) -> tuple[cl.ClosedLoop, list[Check]]:
    """The check of ``table``: the given ``starts`` (else ``choose_starts(k, seed)``), ``runs``
    paths each from ``seed``; returns the loop and one Check per start."""
    loop = cl.cached(table)
    starts = list(starts) if starts else choose_starts(loop, k, seed)
    study = cl.Study(str(table), tuple(tuple(s) for s in starts), runs, dt, max_time, sigma)
    codes, times = cl.simulate(study, seed, workers)
    return loop, [summarise(loop, s, c, t) for s, c, t in zip(starts, codes, times)]


def rows(loop: cl.ClosedLoop, checks: list[Check], dt: float) -> list[dict]:
    """check.csv's rows: the state, table P and T, simulated P and mean T with their intervals,
    whether the table's value is inside, the outcome counts."""
    out = []
    for i, c in enumerate(checks):
        r = {"start": i, **dict(zip(loop.grid.names, c.state))}
        if c.p_table is not None:
            r.update({"P_table": c.p_table, "P_sim": c.p_sim, "P_lo": c.p_lo, "P_hi": c.p_hi,
                      "P_inside": int(c.p_inside)})
        r.update({"T_table": c.t_table, "T_sim": c.t_sim, "T_lo": c.t_lo, "T_hi": c.t_hi, "T_inside": int(c.t_inside),
                  "runs": c.runs, **c.ended, "unfinished": c.unfinished, "dt": dt})
        out.append(r)
    return out


def summary_lines(loop: cl.ClosedLoop, checks: list[Check], runs: int, dt: float, max_time: float) -> list[str]:
    """The printed summary: how many starts agree within their intervals, the worst gaps."""
    k = len(checks)
    kind = cl.MODES[loop.mode]
    lines = [f"{loop.source}: {kind if kind.startswith(loop.problem) else loop.problem + ' ' + kind}, {k} starts x {runs} paths, dt {dt:g} s, "
             f"max time {max_time:g} s"]
    if checks[0].p_table is not None:
        inside = sum(c.p_inside for c in checks)
        gap = max(abs(c.p_sim - c.p_table) for c in checks)
        lines.append(f"P: {inside}/{k} starts inside the 95% Wilson interval; largest |P_sim - P_table| {gap:.3f}")
    inside = sum(c.t_inside for c in checks)
    rel = max(abs(c.t_sim - c.t_table) / max(c.t_table, 1e-12) for c in checks)
    lines.append(f"T: {inside}/{k} starts inside the 95% t interval; largest |T_sim - T_table| / T_table {rel:.2f}")
    left = sum(c.unfinished for c in checks)
    if left:
        lines.append(f"warning: {left} of {k * runs} paths unfinished at {max_time:g} s (counted as no collision, "
                     f"time {max_time:g} s; raise --max-time)")
    return lines


def plot(loop: cl.ClosedLoop, checks: list[Check], path: Path) -> None:
    """check.png: table (x) against simulated (y) with the 95% interval bars, P and T side by side,
    the diagonal where they agree; starts whose table value lies outside drawn in red."""
    from .plots.output import pyplot, save_png

    plt = pyplot()
    has_p = checks[0].p_table is not None
    fig, axes = plt.subplots(1, 2 if has_p else 1, figsize=(10 if has_p else 5.2, 4.6), squeeze=False)
    panels = [("T", "expected time T (s)", [c.t_table for c in checks], [c.t_sim for c in checks],
               [c.t_lo for c in checks], [c.t_hi for c in checks], [c.t_inside for c in checks])]
    if has_p:
        what = "penalty-set probability P" if loop.mode == cl.INSPECTION else "collision probability P"
        panels.insert(0, ("P", what, [c.p_table for c in checks], [c.p_sim for c in checks],
                          [c.p_lo for c in checks], [c.p_hi for c in checks], [c.p_inside for c in checks]))
    for ax, (name, label, x, y, lo, hi, ok) in zip(axes[0], panels):
        x, y, lo, hi, ok = (np.asarray(a, dtype=float) for a in (x, y, lo, hi, ok))
        top = max(np.nanmax(hi), np.nanmax(x), 1e-9) * 1.05
        bottom = 0.0
        ax.plot([bottom, top], [bottom, top], color="0.6", lw=1, zorder=0, label="table = simulated")
        for good, colour, what in ((1.0, "tab:blue", "inside its interval"), (0.0, "tab:red", "outside")):
            m = ok == good
            if m.any():
                ax.errorbar(x[m], y[m], yerr=[np.maximum(y[m] - lo[m], 0.0), np.maximum(hi[m] - y[m], 0.0)], fmt="o", ms=4, capsize=3,
                            color=colour, label=f"table value {what} ({int(m.sum())})")
        ax.set_xlim(bottom, top)
        ax.set_ylim(bottom, top)
        ax.set_xlabel(f"table {label}")
        ax.set_ylabel(f"continuous closed loop {label} (95%)")
        ax.legend(fontsize=8, loc="upper left")
        ax.grid(alpha=0.3)
    runs = checks[0].runs
    fig.suptitle(f"{Path(loop.source).name}: table against {runs} closed-loop paths per start", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)


def is_check_folder(path: Path) -> bool:
    """An empty folder, or one ``tables check`` wrote (run.json lists its files, scenario KIND)."""
    import json

    from .sim.run_folder import is_run_folder

    path = Path(path)
    if not is_run_folder(path):
        return False
    if not any(path.iterdir()):
        return True
    try:
        return json.loads((path / "run.json").read_text()).get("scenario") == KIND
    except (OSError, ValueError):
        return False


def write(folder: Path, loop: cl.ClosedLoop, checks: list[Check], meta: dict) -> None:
    """check.csv, check.png and run.json into ``folder`` (a staged temporary folder)."""
    from .sim.run_folder import write_meta, write_rows

    write_rows(folder / "check.csv", rows(loop, checks, meta["dt"]))
    plot(loop, checks, folder / "check.png")
    write_meta(folder, {"scenario": KIND, **meta})
