"""Plots of the chapter 11 navigation scenarios: single-run snapshots (Figs. 11.3-11.5), the
search's numbers over a run, and the collision study (Figs. 11.6-11.8)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .obstacles import run_extent, draw_world
from .output import pyplot, save_png
from .runs import draw_vehicle, frame_panels, read_series

STUDY_COLORS = {"dfs": "tab:red", "bfs": "tab:blue", "bfsc": "c", "lookahead": "tab:green",
                "max_hazard": "tab:gray"}


def _navigation_panel(ax, s: dict, meta: dict, k: int, size: float) -> None:
    """One snapshot panel at step ``k``: obstacles magenta, the waypoint black, the UAV's path blue."""
    b = s["B"]
    obstacles = [a for a in s if a.startswith("O")]
    draw_world(ax, s, k, meta["d"], meta["r_min"], obstacles, trails=len(obstacles) <= 30)
    for p in ax.patches:
        if p.get_fill():
            p.set_color("m")
    draw_vehicle(ax, b["x"][k], b["y"][k], b["heading"][k], "tab:blue", size)
    if "helped" in b and k < len(b["helped"]) and b["helped"][k] > 0:  # the planner's corner steered to
        ax.plot([b["x"][k], b["goal_x"][k]], [b["y"][k], b["goal_y"][k]], ":", color="tab:green", lw=1)
        ax.plot(b["goal_x"][k], b["goal_y"][k], "+", color="tab:green", ms=9, mew=2)


def _navigation_title(meta: dict, t: np.ndarray) -> str:
    return (f"{meta['controller'].upper()} n_max = {meta['n_max']}, actions "
            f"{', '.join(f'{a:g}' for a in meta['actions'])}; {meta['obstacles']} obstacles "
            f"(d = {meta['d']:g} m, sigma_o = {meta['sigma_o']:g}): {meta['outcome']} at {t[-1]:.1f} s, "
            f"{meta['failures']} failed decisions"
            + (f", {meta['help_steps']} on the planner's help" if meta.get("help_steps") else ""))


def scene(series_csv: Path, meta: dict):
    """The animation of a navigation run (``plots.animate``): the snapshot panel over time."""
    from .animate import Scene, panel_size

    s = read_series(series_csv)
    t = s["B"]["time"]
    xs, ys, pad, size = run_extent(s, 0.1)

    def draw(axes, k):
        _navigation_panel(axes[0], s, meta, k, size)
        axes[0].set_title(f"t = {t[k]:.1f} s", fontsize=9)
        frame_panels(np.asarray(axes), 1, xs, ys, pad)

    return Scene(t, 1, panel_size(xs, ys, pad), draw, _navigation_title(meta, t))


def navigation_run(series_csv: Path, meta: dict, outdir: Path, panels: int = 4) -> list[Path]:
    """snapshots.png: panels (a)-(d) at evenly spaced times (obstacles magenta, waypoint black,
    the UAV's path blue); search.png: V_upper at the state and of the chosen node, the depth of the
    accepted sequence and the failed decisions over time."""
    plt = pyplot()
    s = read_series(series_csv)
    b = s["B"]
    t = b["time"]
    xs, ys, pad, size = run_extent(s, 0.1)
    idx = np.unique(np.linspace(0, len(t) - 1, panels).round().astype(int))
    fig, axes = plt.subplots(2, 2, figsize=(9.2, 8.0), squeeze=False)
    for n, (ax, k) in enumerate(zip(axes.ravel(), idx)):
        _navigation_panel(ax, s, meta, k, size)
        ax.set_title(f"({chr(97 + n)}) t = {t[k]:.1f} s", fontsize=9)
    frame_panels(axes, len(idx), xs, ys, pad)
    fig.suptitle(_navigation_title(meta, t), fontsize=9)
    fig.tight_layout()
    out = [outdir / "snapshots.png"]
    save_png(fig, out[-1])
    plt.close(fig)

    live = ~np.isnan(b.get("V_upper", np.full(len(t), np.nan)))
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    axes[0].semilogy(t[live], np.maximum(b["V_upper"][live], 1e-3), color="k", label="V_upper (11.57) now")
    axes[0].semilogy(t[live], np.maximum(b["V_best"][live], 1e-3), color="tab:blue", lw=0.8,
                     label="V_upper of the chosen node")
    axes[0].set_ylabel("value (s, M on collision)")
    axes[0].legend(fontsize=8)
    axes[1].step(t[live], b["depth"][live], where="post", color="tab:purple")
    axes[1].set_ylabel("depth used")
    fails = live & (b["failed"] > 0)
    axes[1].plot(t[fails], b["depth"][fails], "rx", ms=5, label="failed: no sequence lowers V_upper")
    axes[1].legend(fontsize=8)
    axes[2].step(t, b["control"], where="post", color="tab:blue")
    axes[2].set_ylabel("turn rate (rad/s)")
    axes[2].set_xlabel("time (s)")
    if "helped" in b:  # the steps flown to the planner's corner, shaded
        helped = live & (np.nan_to_num(b["helped"]) > 0)
        for ax in axes:
            ax.fill_between(t, 0, 1, where=helped, step="post", color="tab:green", alpha=0.15, lw=0,
                            transform=ax.get_xaxis_transform(), label="on the planner's help")
        axes[2].legend(fontsize=8)
    fig.tight_layout()
    out.append(outdir / "search.png")
    save_png(fig, out[-1])
    plt.close(fig)
    return out


def study_plot(table: list[dict], path: Path, sigma_o: float | None = None) -> list[Path]:
    """Figs. 11.6-11.8: collision percentage against the number of obstacles per controller, with
    the 95% Wilson intervals as error bars (``table`` from ``sim.navigation.study.study_rows``)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    ctrls = list(dict.fromkeys(r["controller"] for r in table))
    for j, c in enumerate(ctrls):
        rows = sorted((r for r in table if r["controller"] == c), key=lambda r: r["N"])
        N = np.array([r["N"] for r in rows], dtype=float) + (j - (len(ctrls) - 1) / 2) * 0.25
        p = np.array([r["p_collided"] for r in rows]) * 100
        lo = np.array([r["lo"] for r in rows]) * 100
        hi = np.array([r["hi"] for r in rows]) * 100
        ax.errorbar(N, p, yerr=[np.maximum(p - lo, 0), np.maximum(hi - p, 0)], fmt="o-", ms=3.5, lw=1, capsize=2,
                    color=STUDY_COLORS.get(c, f"C{j}"), label=c.upper())
    runs = sorted({r["runs"] for r in table})
    sig = f", sigma_o = {sigma_o:g}" if sigma_o is not None else ""
    ax.set_title(f"collisions vs number of obstacles ({'/'.join(map(str, runs))} runs per N{sig}; "
                 "95% Wilson intervals)", fontsize=9)
    ax.set_xlabel("number of obstacles N")
    ax.set_ylabel("collisions (%)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)
    return [path]
