"""Single-run and Monte Carlo plots of the vehicle scenarios; they read the run's CSV and JSON.

``vehicle_run`` draws Figs. 4.6/4.7/7.6-style trajectory snapshots, Fig. 7.7-style expected
times and hazards (linear and log), and Fig. 7.8-style controls.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .output import pyplot, save_png

COLORS = {"B": "tab:blue", "R": "tab:red", "R1": "tab:red", "R2": "tab:green", "R3": "tab:purple",
          "R4": "tab:gray"}


def read_series(path: Path) -> dict[str, dict[str, np.ndarray]]:
    """series.csv as {agent: {column: float array}} (empty cells -> nan)."""
    by_agent: dict[str, dict[str, list]] = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            cols = by_agent.setdefault(row["agent"], {})
            for k, v in row.items():
                if k == "agent":
                    continue
                cols.setdefault(k, []).append(float(v) if v not in ("", None) else np.nan)
    return {a: {k: np.asarray(v) for k, v in c.items()} for a, c in by_agent.items()}


def _color(name: str, k: int) -> str:
    return COLORS.get(name, f"C{k % 10}")


def draw_vehicle(ax, x, y, th, color, size):
    tri = np.array([[1.0, 0.0], [-0.6, 0.5], [-0.6, -0.5]]) * size
    c, s = np.cos(th), np.sin(th)
    pts = tri @ np.array([[c, s], [-s, c]]) + [x, y]
    ax.fill(pts[:, 0], pts[:, 1], color=color, zorder=3)


def frame_panels(axes, used: int, xs, ys, pad: float) -> None:
    """Snapshot panels on one frame: equal aspect, the same limits (all positions ``xs``, ``ys``
    plus ``pad``), small ticks; panels beyond the first ``used`` are hidden."""
    for ax in axes.ravel()[:used]:
        ax.set_aspect("equal")
        ax.set_xlim(xs.min() - pad, xs.max() + pad)
        ax.set_ylim(ys.min() - pad, ys.max() + pad)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[used:]:
        ax.axis("off")


def draw_tail_sector(ax, x, y, th, sector, color):
    """The tail sector behind a vehicle (where the chaser must be) and its collision disc."""
    from matplotlib.patches import Circle, Wedge

    r_in = max(sector["r_min"], 0.0) if np.isfinite(sector["r_min"]) else 0.0
    deg = np.degrees(th + np.pi)
    ax.add_patch(Wedge((x, y), sector["r_max"], deg - np.degrees(sector["phi_max"]),
                       deg + np.degrees(sector["phi_max"]), width=sector["r_max"] - r_in,
                       color=color, alpha=0.25, lw=0))
    if sector.get("collision", 0) > 0:
        ax.add_patch(Circle((x, y), sector["collision"], fill=False, color=color, lw=0.8))


def _extent(s: dict) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Every position of a duel / intercept run (xs, ys), the panels' pad and the vehicles' size (m)."""
    xs = np.concatenate([s[a]["x"] for a in s])
    ys = np.concatenate([s[a]["y"] for a in s])
    span = max(np.ptp(xs), np.ptp(ys), 0.5)
    return xs, ys, 0.1 * span, 0.03 * span


def _vehicle_panel(ax, s: dict, meta: dict, k: int) -> None:
    """One snapshot panel of a duel / intercept run at step ``k``: the paths so far, each vehicle,
    the tail sectors and collision discs (the reds' in an intercept, both in a duel)."""
    agents = list(s)
    size = _extent(s)[3]
    for j, a in enumerate(agents):
        c = _color(a, j)
        ax.plot(s[a]["x"][:k + 1], s[a]["y"][:k + 1], color=c, lw=1)
        if meta["agents"].get(a) == "red" or meta["scenario"] == "duel":
            draw_tail_sector(ax, s[a]["x"][k], s[a]["y"][k], s[a]["heading"][k], meta["sector"], c)
        draw_vehicle(ax, s[a]["x"][k], s[a]["y"][k], s[a]["heading"][k], c, size)
    ax.set_title(f"t = {s[agents[0]]['time'][k]:.2f} s", fontsize=9)


def _vehicle_title(meta: dict, t: np.ndarray) -> str:
    return (f"{meta['scenario']}: {meta['outcome']}" + (f" ({meta['red']})" if meta.get("red") else "")
            + f" at {t[-1]:.2f} s")


def scene(series_csv: Path, meta: dict):
    """The animation of a duel / intercept run (``plots.animate``): the snapshot panel over time."""
    from .animate import Scene, panel_size

    s = read_series(series_csv)
    t = s[next(iter(s))]["time"]
    xs, ys, pad, _ = _extent(s)

    def draw(axes, k):
        _vehicle_panel(axes[0], s, meta, k)
        frame_panels(np.asarray(axes), 1, xs, ys, pad)

    return Scene(t, 1, panel_size(xs, ys, pad), draw, _vehicle_title(meta, t))


def vehicle_run(series_csv: Path, meta: dict, outdir: Path, panels: int = 6) -> list[Path]:
    """snapshots.png, times.png and controls.png for one duel / intercept run."""
    plt = pyplot()
    s = read_series(series_csv)
    agents = list(s)
    t = s[agents[0]]["time"]
    reds = [a for a in agents if meta["agents"].get(a) == "red"]
    out = []

    # snapshots: the trajectories so far at evenly spaced times, the last at the end
    xs, ys, pad, size = _extent(s)
    idx = np.unique(np.linspace(0, len(t) - 1, panels).round().astype(int))
    cols = min(3, len(idx))
    rows = -(-len(idx) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.9 * rows), squeeze=False)
    for ax, k in zip(axes.ravel(), idx):
        _vehicle_panel(ax, s, meta, k)
    frame_panels(axes, len(idx), xs, ys, pad)
    fig.suptitle(_vehicle_title(meta, t), fontsize=10)
    fig.tight_layout()
    out.append(outdir / "snapshots.png")
    save_png(fig, out[-1])
    plt.close(fig)

    # expected times and hazards over time
    if meta["scenario"] == "duel":
        curves = [(a, s[a]["time"], s[a]["T"], s[a]["H"]) for a in agents]
        label = {"B": "B to R's tail", "R": "R to B's tail"}
    else:
        b = s["B"]
        curves = [(r, b["time"], b[f"T[{r}]"], b[f"H[{r}]"]) for r in reds]
        label = {r: r for r in reds}
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for j, (name, tt, T, H) in enumerate(curves):
        c = _color(name, j)
        axes[0].plot(tt, T, color=c, label=label.get(name, name))
        axes[1].semilogy(tt, np.maximum(H, 1e-12), color=c)
        axes[2].plot(tt, H, color=c)
    axes[0].set_ylabel("expected time T (s)")
    finite = np.concatenate([T[np.isfinite(T)] for _, _, T, _ in curves])
    if finite.size:
        axes[0].set_ylim(0, min(finite.max(), 3 * np.median(finite) + 1) * 1.05)
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("hazard H (log)")
    axes[2].set_ylabel("hazard H")
    axes[2].set_xlabel("time (s)")
    fig.suptitle("expected times and hazards from the one-on-one tables", fontsize=10)
    fig.tight_layout()
    out.append(outdir / "times.png")
    save_png(fig, out[-1])
    plt.close(fig)

    # controls: one panel per signal (Fig. 7.8), the look-ahead's u_B on top
    if meta["scenario"] == "duel":
        signals = [(f"u_{a}", s[a]["time"], s[a]["control"], _color(a, j)) for j, a in enumerate(agents)]
    else:
        b = s["B"]
        signals = [("u_B (7.48)", b["time"], b["control"], "tab:blue")]
        signals += [(f"u_B{r[1:]} (one-on-one to {r})", b["time"], b[f"u[{r}]"], _color(r, j)) for j, r in enumerate(reds)]
    fig, axes = plt.subplots(len(signals), 1, figsize=(7, 1.3 * len(signals) + 0.8), sharex=True, squeeze=False)
    for ax, (name, tt, u, c) in zip(axes[:, 0], signals):
        ax.step(tt, u, where="post", color=c, lw=0.9)
        ax.set_ylabel(name, fontsize=7, rotation=0, ha="right", va="center")
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle("turn rates (rad/s)", fontsize=10)
    fig.tight_layout()
    out.append(outdir / "controls.png")
    save_png(fig, out[-1])
    plt.close(fig)
    return out


def outcome_histogram(rows: list[dict], outcomes: tuple[str, ...], path: Path) -> list[Path]:
    """Histogram of the run times per outcome, with each outcome's rate in the legend."""
    plt = pyplot()
    n = len(rows)
    fig, ax = plt.subplots(figsize=(7, 4))
    times = np.array([r["time"] for r in rows], dtype=float)
    bins = np.linspace(0, times.max() if n else 1, 31)
    for j, name in enumerate(outcomes):
        tt = [r["time"] for r in rows if r["outcome"] == name]
        if tt:
            ax.hist(tt, bins=bins, alpha=0.6, color=f"C{j}", label=f"{name}: {len(tt)}/{n} ({len(tt) / n:.1%})")
    ax.set_xlabel("time at the end of the run (s)")
    ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)
    return [path]
