"""Team inspection plots (chapters 6 and 9); they read the run's series CSV or the study's summary rows.

* :func:`team_run` — one run, per mode: Fig. 6.5 / 9.7-style trajectory snapshots (panels A-F at the
  start, the switches and the inspections) and Fig. 6.6 / 9.8-style cost of the current assignment and
  the assignment over time.
* :func:`study_histograms` — Figs. 9.9 / 9.11: histograms of the time to inspect the last red and of
  the expected time left right after the next-to-last inspection, sequential (thin) vs dynamic (thick).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .output import pyplot, save_csv, save_png
from .runs import draw_tail_sector, draw_vehicle, frame_panels

TEXT_COLUMNS = ("agent", "mode", "target", "assignment")
BLUE_COLORS = ("tab:blue", "tab:cyan", "navy", "tab:purple", "tab:olive", "tab:brown")
RED_COLORS = ("tab:red", "tab:orange", "tab:pink", "darkred", "goldenrod", "tab:brown", "salmon", "crimson")


def read_team_series(path: Path) -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """series.csv as {mode: {agent: {column: array}}}: text columns as str arrays, others float (nan
    for empty cells)."""
    out: dict[str, dict[str, dict[str, list]]] = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            cols = out.setdefault(row["mode"], {}).setdefault(row["agent"], {})
            for k, v in row.items():
                if k in ("agent", "mode"):
                    continue
                if k in TEXT_COLUMNS:
                    cols.setdefault(k, []).append(v or "")
                else:
                    cols.setdefault(k, []).append(float(v) if v not in ("", None) else np.nan)
    return {m: {a: {k: np.asarray(v) for k, v in c.items()} for a, c in ag.items()} for m, ag in out.items()}


def _car(ax, x, y, th, color, size):
    """A red ground vehicle as a small rectangle along its heading."""
    box = np.array([[0.7, 0.35], [-0.7, 0.35], [-0.7, -0.35], [0.7, -0.35]]) * size
    c, s = np.cos(th), np.sin(th)
    pts = box @ np.array([[c, s], [-s, c]]) + [x, y]
    ax.fill(pts[:, 0], pts[:, 1], color=color, zorder=3)


def _panel_steps(t: np.ndarray, inspections: list[float], switches: list[float], panels: int) -> list[int]:
    """Step indices of the snapshot panels: the start, every inspection, then switches while there is
    room (the earliest first); evenly thinned if the inspections alone are too many; the last step last."""
    def step(time):
        return int(np.clip(np.searchsorted(t, time - 1e-9), 0, len(t) - 1))

    keys = [0] + [step(x) for x in inspections]
    keys = sorted(set(keys) | {len(t) - 1})
    extra = [step(x) for x in switches if step(x) not in keys]
    for k in extra:
        if len(keys) >= panels:
            break
        keys = sorted(set(keys) | {k})
    if len(keys) > panels:
        pick = np.unique(np.linspace(0, len(keys) - 1, panels).round().astype(int))
        keys = [keys[i] for i in pick]
    return keys


def team_run(series_csv: Path, meta: dict, outdir: Path, panels: int = 6) -> list[Path]:
    """trajectories_<mode>.png and assignment_<mode>.png for every mode of one run."""
    data = read_team_series(series_csv)
    out = []
    for mode, agents in data.items():
        events = meta["events"][mode]
        out += _trajectories(mode, agents, meta, events, outdir / f"trajectories_{mode}.png", panels)
        out += _assignment(mode, agents, meta, events, outdir / f"assignment_{mode}.png")
    return out


def _split(agents: dict, meta: dict):
    blues = [a for a in agents if meta["agents"].get(a) == "blue"]
    reds = [a for a in agents if meta["agents"].get(a) == "red"]
    return blues, reds


def _extent(agents: dict) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Every position of a mode's agents (xs, ys), the panels' pad and the vehicles' size (m)."""
    xs = np.concatenate([agents[a]["x"] for a in agents])
    ys = np.concatenate([agents[a]["y"] for a in agents])
    span = max(np.ptp(xs), np.ptp(ys), 0.5)
    return xs, ys, 0.06 * span, 0.025 * span


def _team_panel(ax, agents: dict, meta: dict, k: int, size: float) -> str:
    """One snapshot panel of a mode at step ``k``: the reds (gray once inspected, else with their
    tail sectors), the blues with a dotted line to their red; returns the assignment's label."""
    blues, reds = _split(agents, meta)
    for i, a in enumerate(reds):
        s = agents[a]
        done = bool(s["inspected"][k])
        c = "0.6" if done else RED_COLORS[i % len(RED_COLORS)]
        ax.plot(s["x"][:k + 1], s["y"][:k + 1], color=c, lw=0.8)
        if not done:
            draw_tail_sector(ax, s["x"][k], s["y"][k], s["heading"][k], meta["sector"], c)
        _car(ax, s["x"][k], s["y"][k], s["heading"][k], c, size)
        ax.annotate(a, (s["x"][k], s["y"][k]), xytext=(3, 3), textcoords="offset points", fontsize=7, color=c)
    for j, a in enumerate(blues):
        s = agents[a]
        c = BLUE_COLORS[j % len(BLUE_COLORS)]
        ax.plot(s["x"][:k + 1], s["y"][:k + 1], color=c, lw=1.1)
        tgt = s["target"][k]
        if tgt:
            r = agents[tgt]
            ax.plot([s["x"][k], r["x"][k]], [s["y"][k], r["y"][k]], ls=":", color=c, lw=0.9)
        draw_vehicle(ax, s["x"][k], s["y"][k], s["heading"][k], c, size * 1.3)
        ax.annotate(a, (s["x"][k], s["y"][k]), xytext=(3, -9), textcoords="offset points", fontsize=7, color=c)
    return agents[blues[0]]["assignment"][k]


def _team_title(mode: str, events: dict) -> str:
    times = ", ".join(f"{e['red']} by {e['blue']} at {e['time']:.1f} s" for e in events["inspections"])
    return f"{mode} re-assignment: {len(events['switches'])} switches; inspected {times or 'none'}"


def scene(series_csv: Path, meta: dict):
    """The animation of an inspection run (``plots.animate``): one snapshot panel per mode, side
    by side on one clock (a mode that is done stays at its last step)."""
    from .animate import Scene, panel_size

    data = read_team_series(series_csv)
    modes = list(data)
    clocks = {m: data[m][_split(data[m], meta)[0][0]]["time"] for m in modes}
    t = max(clocks.values(), key=len)
    # the same limits in every panel, so the two modes can be compared
    xs = np.concatenate([_extent(data[m])[0] for m in modes])
    ys = np.concatenate([_extent(data[m])[1] for m in modes])
    span = max(np.ptp(xs), np.ptp(ys), 0.5)
    pad, size = 0.06 * span, 0.025 * span

    def draw(axes, k):
        for ax, m in zip(axes, modes):
            km = int(min(np.searchsorted(clocks[m], t[k] - 1e-9), len(clocks[m]) - 1))
            label = _team_panel(ax, data[m], meta, km, size)
            ax.set_title(f"{m}: t = {clocks[m][km]:.1f} s" + (f"   {label}" if label else ""), fontsize=8)
        frame_panels(np.asarray(axes), len(axes), xs, ys, pad)

    title = "\n".join(_team_title(m, meta["events"][m]) for m in modes)
    return Scene(t, len(modes), panel_size(xs, ys, pad), draw, title)


def _trajectories(mode, agents, meta, events, path: Path, panels: int) -> list[Path]:
    plt = pyplot()
    blues, reds = _split(agents, meta)
    t = agents[blues[0]]["time"]
    xs, ys, pad, size = _extent(agents)
    steps = _panel_steps(t, [e["time"] for e in events["inspections"]], [e["time"] for e in events["switches"]],
                         panels)
    cols = min(3, len(steps))
    rows = -(-len(steps) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.9 * rows), squeeze=False)
    for n_ax, (ax, k) in enumerate(zip(axes.ravel(), steps)):
        label = _team_panel(ax, agents, meta, k, size)
        ax.set_title(f"{chr(65 + n_ax)}: t = {t[k]:.1f} s" + (f"   {label}" if label else ""), fontsize=8)
    frame_panels(axes, len(steps), xs, ys, pad)
    fig.suptitle(_team_title(mode, events), fontsize=9)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)
    return [path]


def _assignment(mode, agents, meta, events, path: Path) -> list[Path]:
    """(a) the cost C_k(t) (9.26) of the assignment in force and its C_k(tau^s); (b) each blue's red."""
    plt = pyplot()
    blues, reds = _split(agents, meta)
    b = agents[blues[0]]
    t = b["time"]
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(7.5, 6.2), sharex=True)
    ax0.plot(t, b["cost"], color="k", lw=1.3, label="C_k(t), cost of the current assignment")
    ax0.plot(t, b["cost_at_switch"], color="tab:gray", lw=0.9, ls="--", label="C_k(tau^s)")
    ax0.axhline(meta["threshold"], color="tab:green", lw=0.8, ls=":", label=f"threshold C_ = {meta['threshold']:.3g} s")
    for e in events["inspections"]:
        for ax in (ax0, ax1):
            ax.axvline(e["time"], color="tab:red", lw=0.7, ls=":")
        ax0.annotate(f"{e['red']}", (e["time"], 0), xytext=(2, 2), textcoords="offset points", fontsize=7,
                     color="tab:red")
    sw = events["switches"]
    if sw:
        ax0.plot([e["time"] for e in sw], [e["new_cost"] for e in sw], "v", color="tab:orange", ms=5,
                 label="switch (9.27)")
    ax0.set_ylabel("expected time (s)")
    ax0.set_ylim(bottom=0)
    ax0.legend(fontsize=7)
    ax0.set_title("a) cost of the current assignment (the longest expected time of the assignment)", fontsize=9)
    red_index = {r: i + 1 for i, r in enumerate(reds)}
    for j, a in enumerate(blues):
        y = np.array([red_index.get(x, np.nan) for x in agents[a]["target"]], dtype=float)
        off = (j - (len(blues) - 1) / 2) * 0.08
        ax1.step(t, y + off, where="post", color=BLUE_COLORS[j % len(BLUE_COLORS)], lw=1.4, label=f"{a}'s red")
    ax1.set_yticks(range(1, len(reds) + 1), reds)
    ax1.set_ylim(0.5, len(reds) + 0.5)
    ax1.set_xlabel("time (s)")
    ax1.legend(fontsize=7, ncol=len(blues))
    ax1.set_title("b) the current assignment", fontsize=9)
    fig.suptitle(f"{mode} re-assignment, p = {meta['p']:g}", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)
    return [path]


def _values(rows, name) -> np.ndarray:
    return np.array([float(r[name]) for r in rows if name in r], dtype=float)


def study_histograms(rows: list[dict], path: Path, long_time: float = 700.0, width: float = 10.0) -> list[Path]:
    """Figs. 9.9 / 9.11 (PNG, and the bin counts as CSV next to it).

    Left: the time to inspect the last red, per mode; runs over ``long_time`` are drawn as one dashed bar
    at ``long_time + 100`` s (Fig. 9.9's "portion of sequential runs that took longer than 700 s").
    Right: the expected time to inspect the last red right after the next-to-last inspection (the cost of
    the assignment solved then). Thin line: sequential; thick: dynamic.
    """
    plt = pyplot()
    m = int(rows[0]["reds"])
    modes = [md for md in ("sequential", "dynamic") if f"{md}_time" in rows[0]]
    style = {"sequential": dict(lw=0.9, color="k"), "dynamic": dict(lw=2.2, color="tab:blue")}
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.2))
    times = {md: _values(rows, f"{md}_time") for md in modes}
    top = max(min(float(np.max(v)), long_time) for v in times.values())
    bins = np.arange(0.0, top + width, width)
    table: dict[str, np.ndarray] = {"bin_lo": bins[:-1], "bin_hi": bins[1:]}
    for md in modes:
        v = times[md]
        short, long = v[v <= long_time], int((v > long_time).sum())
        counts, _ = np.histogram(short, bins=bins)
        table[f"{md}_time_runs"] = counts
        ax0.stairs(counts, bins, label=f"{md}: mean {v.mean():.1f} s (std {v.std(ddof=1) if v.size > 1 else 0:.1f}), "
                   f"max {v.max():.0f} s, {long} over {long_time:g} s", **style[md])
        if long:
            x0 = long_time + 100.0
            ax0.stairs([long], [x0 - width / 2, x0 + width / 2], ls="--", **style[md])
    ax0.set_xlabel("time to inspect the last red (s)")
    ax0.set_ylabel("runs")
    ax0.legend(fontsize=7)
    ax0.set_title(f"{len(rows)} runs, {rows[0]['blues']} blues / {m} reds", fontsize=9)
    if m >= 2:
        costs = {md: _values(rows, f"{md}_cost{m - 1}") for md in modes}
        finite = np.concatenate([c[np.isfinite(c)] for c in costs.values()])
        cb = np.linspace(0.0, float(finite.max()) if finite.size else 1.0, 31)
        for md in modes:
            c = costs[md][np.isfinite(costs[md])]
            counts, _ = np.histogram(c, bins=cb)
            ax1.stairs(counts, cb, label=f"{md}: mean {c.mean():.1f} s (std {c.std(ddof=1) if c.size > 1 else 0:.1f})",
                       **style[md])
        ax1.set_xlabel(f"expected time to inspect the last red after inspection {m - 1} (s)")
        ax1.legend(fontsize=7)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)
    save_csv(path.with_suffix(".csv"), table)
    return [path, path.with_suffix(".csv")]
