"""Chapter 10 plots: shadows (Fig. 10.4), run snapshots (Figs. 10.5, 10.6), the study (Fig. 10.7).

They read the run's series CSV and meta; shadows are recomputed from the buildings in the meta
(geometry, no table).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry.shadows import compute_shadows, shadow_obstacles
from .output import pyplot, save_png
from .runs import draw_vehicle, frame_panels, read_series

COLORS = {"orbit": "tab:blue", "avoid": "tab:red"}
LABELS = {"orbit": "orbit (ignores shadows)", "avoid": "shadow-avoiding (10.27)"}


def _points(meta: dict) -> np.ndarray:
    fp, hs = np.asarray(meta["footprints"], dtype=float), np.asarray(meta["heights"], dtype=float)
    if len(fp) == 0:
        return np.zeros((0, 8, 3))
    top = np.minimum(hs, meta["altitude"])
    lo = np.full_like(top, meta["h_min"])
    return np.concatenate([np.concatenate([fp, np.repeat(z[:, None, None], 4, axis=1)], axis=2)
                           for z in (lo, top)], axis=1)


def _world(ax, meta: dict, target, obstacles: bool = True) -> None:
    """Buildings (red), the shadows for ``target`` (green) and their obstacles (gray circles)."""
    from matplotlib.patches import Circle, Polygon

    sh = compute_shadows(_points(meta), target, meta["altitude"])
    for hull in sh.hulls:
        ax.add_patch(Polygon(hull, closed=True, color="tab:green", alpha=0.35, lw=0))
    if obstacles:
        for p in shadow_obstacles(sh, meta["spacing"], meta["reach"]):
            ax.add_patch(Circle(p, meta["spacing"] / 2, fill=False, color="0.5", lw=0.4))
    for fp in meta["footprints"]:
        ax.add_patch(Polygon(np.asarray(fp), closed=True, color="tab:red", alpha=0.8, lw=0))
    if meta.get("path"):
        path = np.asarray(meta["path"])
        ax.plot(path[:, 0], path[:, 1], color="gold", lw=2, zorder=1)
    ax.plot(*target, marker="o", ms=7, mfc="none", mec="k", mew=1.5, zorder=4)
    ax.plot(*target, marker="+", ms=7, color="k", zorder=4)


def _urban_panel(ax, meta: dict, agents: dict, ctrls: list[str], k: int) -> None:
    """One snapshot panel at step ``k``: the world for the target's position then, each
    controller's path so far and its UAV."""
    T = agents["T"]
    _world(ax, meta, (T["x"][k], T["y"][k]))
    for c in ctrls:
        a = agents[c]
        ax.plot(a["x"][:k + 1], a["y"][:k + 1], color=COLORS[c], lw=1.2, label=LABELS[c])
        draw_vehicle(ax, a["x"][k], a["y"][k], a["heading"][k], COLORS[c], 9.0)
    ax.set_title(f"t = {T['time'][k]:.1f} s", fontsize=9)


def _urban_title(meta: dict) -> str:
    return (f"{len(meta['footprints'])} buildings, UAV at {meta['altitude']:g} m: shadows (green) "
            "for the target's position (circle), their obstacles (gray)")


def scene(series_csv: Path, meta: dict):
    """The animation of an urban run (``plots.animate``): the snapshot panel over time, both
    controllers over the shadows of the target's current position."""
    from .animate import Scene, panel_size

    agents = read_series(series_csv)
    T = agents["T"]
    ctrls = [c for c in meta["controllers"] if c in agents]
    xs = np.concatenate([T["x"]] + [agents[c]["x"] for c in ctrls])
    ys = np.concatenate([T["y"]] + [agents[c]["y"] for c in ctrls])

    def draw(axes, k):
        _urban_panel(axes[0], meta, agents, ctrls, k)
        frame_panels(np.asarray(axes), 1, xs, ys, 60.0)
        axes[0].legend(fontsize=7, loc="lower left")

    return Scene(T["time"], 1, panel_size(xs, ys, 60.0), draw, _urban_title(meta))


def urban_run(series_csv: Path, meta: dict, outdir: Path, panels: int = 4) -> list[Path]:
    """snapshots.png (trajectories to each snapshot time over that time's shadows), shadows.png
    (the shadows at two target times), series.png (distance to the target and the in-shadow flag)."""
    plt = pyplot()
    agents = read_series(series_csv)
    T = agents["T"]
    t = T["time"]
    ctrls = [c for c in meta["controllers"] if c in agents]
    times = meta.get("snapshots") or list(np.linspace(t[0], t[-1], panels))
    steps = [int(np.clip(np.searchsorted(t, x), 0, len(t) - 1)) for x in times]
    xs = np.concatenate([T["x"]] + [agents[c]["x"] for c in ctrls])
    ys = np.concatenate([T["y"]] + [agents[c]["y"] for c in ctrls])
    out = []
    fig, axes = plt.subplots(1, len(steps), figsize=(4.2 * len(steps), 4.4), squeeze=False)
    for ax, k in zip(axes[0], steps):
        _urban_panel(ax, meta, agents, ctrls, k)
    frame_panels(axes, len(steps), xs, ys, 60.0)
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle(_urban_title(meta), fontsize=9)
    fig.tight_layout()
    save_png(fig, outdir / "snapshots.png")
    plt.close(fig)
    out.append(outdir / "snapshots.png")
    out.append(shadow_panels(meta, [(T["x"][k], T["y"][k]) for k in
                                    [int(np.clip(np.searchsorted(t, x), 0, len(t) - 1)) for x in meta["shadow_times"]]],
                             outdir / "shadows.png"))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for c in ctrls:
        a = agents[c]
        a1.plot(a["time"], a["r_T"], color=COLORS[c], lw=1, label=LABELS[c])
        a2.step(a["time"], a["in_shadow"] + (0.05 if c == "orbit" else 0.0), where="post", color=COLORS[c], lw=1)
    a1.axhline(meta["d"], color="k", ls=":", lw=1)
    a1.set_ylabel("r_T (m)")
    a1.legend(fontsize=7)
    a2.set_ylabel("in shadow")
    a2.set_yticks([0, 1])
    a2.set_xlabel("time (s)")
    fig.tight_layout()
    save_png(fig, outdir / "series.png")
    plt.close(fig)
    out.append(outdir / "series.png")
    return out


def shadow_panels(meta: dict, targets: list, path: Path) -> Path:
    """Fig. 10.4: a 3-D view of the buildings and the target, then the shadows (top view) for
    each target position."""
    plt = pyplot()
    fig = plt.figure(figsize=(4.4 * (len(targets) + 1), 4.4))
    ax3 = fig.add_subplot(1, len(targets) + 1, 1, projection="3d")
    for fp, h in zip(meta["footprints"], meta["heights"]):
        fp = np.asarray(fp)
        x0, y0 = fp.min(axis=0)
        x1, y1 = fp.max(axis=0)
        ax3.bar3d(x0, y0, 0, x1 - x0, y1 - y0, h, color="tab:red", alpha=0.6, shade=True)
    ax3.scatter([targets[0][0]], [targets[0][1]], [0], color="k", marker="x")
    ax3.set_zlim(0, meta["altitude"])
    ax3.set_title(f"buildings; UAV plane at {meta['altitude']:g} m", fontsize=9)
    ax3.tick_params(labelsize=6)
    fp_all = np.concatenate([np.asarray(f) for f in meta["footprints"]]) if meta["footprints"] else np.zeros((1, 2))
    for i, tg in enumerate(targets):
        ax = fig.add_subplot(1, len(targets) + 1, i + 2)
        _world(ax, meta, tg, obstacles=False)
        ax.set_aspect("equal")
        pad = 120.0
        ax.set_xlim(fp_all[:, 0].min() - pad, fp_all[:, 0].max() + pad)
        ax.set_ylim(fp_all[:, 1].min() - pad, fp_all[:, 1].max() + pad)
        ax.set_title(f"shadows for the target at ({tg[0]:.0f}, {tg[1]:.0f}) m", fontsize=9)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    save_png(fig, path)
    plt.close(fig)
    return path


def study_plot(rows: list[dict], png: Path, csv_path: Path) -> list[Path]:
    """Fig. 10.7: mean percent of time in shadow per N_B, both controllers, one-standard-deviation
    bars (dashed), and the CSV of the numbers (the 95% interval of each mean too)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    cols = {"buildings": [], "controller": [], "runs": [], "mean_pct": [], "std_pct": [], "ci95_lo": [], "ci95_hi": []}
    for r in rows:
        for k in cols:
            cols[k].append(r[k])
    for j, c in enumerate(("orbit", "avoid")):
        sel = [r for r in rows if r["controller"] == c]
        if not sel:
            continue
        n = np.array([r["buildings"] for r in sel], dtype=float) + (j - 0.5) * 0.12
        m = np.array([r["mean_pct"] for r in sel])
        sd = np.nan_to_num(np.array([r["std_pct"] for r in sel]))
        ax.plot(n, m, "o-", color=COLORS[c], label=LABELS[c])
        eb = ax.errorbar(n, m, yerr=sd, fmt="none", ecolor=COLORS[c], capsize=3, lw=1)
        eb[-1][0].set_linestyle("--")
    ax.set_xlabel("number of buildings N_B")
    ax.set_ylabel("time in shadow (%)")
    runs = sorted({r["runs"] for r in rows if r["controller"] in ("orbit", "avoid")})
    ax.set_title(f"Fig. 10.7: mean and one standard deviation, {'/'.join(map(str, runs))} runs per N_B", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_png(fig, png)
    plt.close(fig)
    # the CSV with the controller as a column of text: plain csv, not save_csv's numbers only
    import csv

    tmp = csv_path.with_name(f".{csv_path.name}.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(cols))
        for i in range(len(rows)):
            w.writerow([cols[k][i] if not isinstance(cols[k][i], float) else f"{cols[k][i]:.6g}" for k in cols])
    tmp.replace(csv_path)
    return [png, csv_path]
