"""Plots of the obstacle scenarios (chapters 5 and 8): single-run snapshots (Figs. 5.5, 5.6, 8.4
style), the run's values and controls, and the collision study (Fig. 8.5)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .output import pyplot, save_png, save_rows
from .runs import draw_vehicle, frame_panels, read_series


def draw_world(ax, s, k, d, r_min, obstacles, trails=True):
    from matplotlib.patches import Circle

    b = s["B"]
    ax.plot(b["x"][:k + 1], b["y"][:k + 1], color="tab:blue", lw=1.1)
    for name in obstacles:
        o = s[name]
        if trails:
            ax.plot(o["x"][:k + 1], o["y"][:k + 1], color="tab:red", lw=0.5, alpha=0.5)
        ax.add_patch(Circle((o["x"][k], o["y"][k]), d, color="tab:red", alpha=0.55, lw=0))
    w = s["W"]
    ax.plot(w["x"][:k + 1], w["y"][:k + 1], color="k", lw=0.5, alpha=0.5)
    ax.add_patch(Circle((w["x"][k], w["y"][k]), max(r_min, 0.02), fill=False, color="k", lw=1.2))


def run_extent(s: dict, pad: float) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Every position of the run (xs, ys), the panels' pad (``pad`` of the span) and the UAV's size."""
    xs = np.concatenate([s[a]["x"] for a in s])
    ys = np.concatenate([s[a]["y"] for a in s])
    span = max(np.ptp(xs), np.ptp(ys), 0.5)
    return xs, ys, pad * span, 0.025 * span


def _obstacle_panel(ax, s: dict, meta: dict, k: int, size: float) -> None:
    """One snapshot panel at step ``k``: the world (obstacles, waypoint, paths so far) and the UAV."""
    b = s["B"]
    obstacles = [a for a in s if a.startswith("O")]
    draw_world(ax, s, k, meta["d"], meta["r_min"], obstacles, trails=len(obstacles) <= 30)
    draw_vehicle(ax, b["x"][k], b["y"][k], b["heading"][k], "tab:blue", size)


def _obstacle_title(meta: dict, t: np.ndarray) -> str:
    what = {"hazard": "T + sum H (5.38)", "safe": "V_w + sum V_o (8.38)"}.get(meta.get("obstacle_kind"), "")
    if meta.get("obstacle_kind") == "safe" and meta.get("obstacle_value") == "hazard":
        what = "V_w + sum (V_o - T_o) (8.38), time counted once"
    if meta.get("controller") != "composed":
        what = meta.get("controller", "")
    return (f"{what}, {meta['obstacles']} obstacle(s) (radius {meta['d']:g} m, red), waypoint (black): "
            f"{meta['outcome']} at {t[-1]:.1f} s")


def scene(series_csv: Path, meta: dict):
    """The animation of an obstacles run (``plots.animate``): the snapshot panel over time."""
    from .animate import Scene, panel_size

    s = read_series(series_csv)
    t = s["B"]["time"]
    xs, ys, pad, size = run_extent(s, 0.15)

    def draw(axes, k):
        _obstacle_panel(axes[0], s, meta, k, size)
        axes[0].set_title(f"t = {t[k]:.1f} s", fontsize=9)
        frame_panels(np.asarray(axes), 1, xs, ys, pad)

    return Scene(t, 1, panel_size(xs, ys, pad), draw, _obstacle_title(meta, t))


def obstacle_run(series_csv: Path, meta: dict, outdir: Path, panels: int = 4) -> list[Path]:
    """snapshots.png (trajectory so far at evenly spaced times), values.png (V_w, the obstacles'
    sum and largest value, the composite cost per candidate) and controls.png."""
    plt = pyplot()
    s = read_series(series_csv)
    b = s["B"]
    t = b["time"]
    out = []
    xs, ys, pad, size = run_extent(s, 0.15)
    idx = np.unique(np.linspace(0, len(t) - 1, panels).round().astype(int))
    cols = min(3 if len(idx) > 4 else 2, len(idx))
    rows = -(-len(idx) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 4.0 * rows), squeeze=False)
    for n, (ax, k) in enumerate(zip(axes.ravel(), idx)):
        _obstacle_panel(ax, s, meta, k, size)
        ax.set_title(f"{chr(97 + n)}) t = {t[k]:.1f} s", fontsize=9)
    frame_panels(axes, len(idx), xs, ys, pad)
    fig.suptitle(_obstacle_title(meta, t), fontsize=10)
    fig.tight_layout()
    out.append(outdir / "snapshots.png")
    save_png(fig, out[-1])
    plt.close(fig)

    if "V_w" in b:
        costs = sorted((k for k in b if k.startswith("cost[")), key=lambda c: float(c[5:-1]))
        fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        axes[0].plot(t, b["V_w"], color="k", label="V_w at the waypoint's cell")
        axes[0].plot(t, b["r_w"] / max(np.nanmax(b["r_w"]), 1e-9) * np.nanmax(b["V_w"]), color="0.6", lw=0.8,
                     label="r_w (scaled)")
        axes[0].set_ylabel("waypoint (s)")
        axes[0].legend(fontsize=8)
        axes[1].semilogy(t, np.maximum(b["V_o_max"], 1e-6), color="tab:red", label="largest obstacle value")
        axes[1].semilogy(t, np.maximum(b["V_o_sum"], 1e-6), color="tab:orange", lw=0.8, label="sum over obstacles")
        axes[1].set_ylabel("obstacle values")
        axes[1].legend(fontsize=8)
        for j, c in enumerate(costs):
            axes[2].plot(t, b[c], lw=0.8, color=f"C{j}", label=f"u = {c[5:-1]}")
        axes[2].set_yscale("symlog", linthresh=1.0)
        axes[2].set_ylabel("composite cost")
        axes[2].set_xlabel("time (s)")
        axes[2].legend(fontsize=8, ncol=len(costs))
        fig.tight_layout()
        out.append(outdir / "values.png")
        save_png(fig, out[-1])
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3.0))
    ax.step(t, b["control"], where="post", color="tab:blue")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("turn rate (rad/s)")
    fig.tight_layout()
    out.append(outdir / "controls.png")
    save_png(fig, out[-1])
    plt.close(fig)
    return out


def _read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k, v in r.items():
            try:
                r[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def collision_table(folders: list[Path]) -> list[dict]:
    """One row per study folder (a ``simulate obstacles --runs`` output with the reference): N,
    runs, the controlled and the no-control collision rates with Wilson 95% intervals, the
    outcome counts (timeouts included), the no-control per-interval rate, (8.44) and the static
    straight-line prediction."""
    import yaml

    from ..sim.stats import wilson

    table = []
    for folder in folders:
        folder = Path(folder)
        rows = _read_rows(folder / "summary.csv")
        meta = json.loads((folder / "run.json").read_text())
        if not rows or "reference_outcome" not in rows[0] or "p_8_44" not in rows[0]:
            raise ValueError(f"{folder}: not a study with random placement and the reference "
                             "(random: and reference.enabled: true)")
        n = len(rows)
        eff = yaml.safe_load(meta.get("config_yaml", "")) or {}
        row = {"N": int(rows[0]["obstacles"]), "runs": n, "seed": meta.get("seed"),
               "obstacle_value": eff.get("obstacle_value", ""), "form": eff.get("form", ""),
               "buffer": eff.get("buffer"), "max_time": (eff.get("timing") or {}).get("max_time")}
        for prefix, key in (("", "outcome"), ("reference_", "reference_outcome")):
            for name in ("reached", "collided", "timeout"):
                row[f"{prefix}{name}"] = sum(r[key] == name for r in rows)
            k = row[f"{prefix}collided"]
            lo, hi = wilson(k, n)
            label = "controlled" if not prefix else "no_control"
            row.update({f"p_{label}": k / n, f"p_{label}_lo": lo, f"p_{label}_hi": hi})
        steps = sum(r["reference_steps"] for r in rows)
        lo, hi = wilson(row["reference_collided"], steps)
        row.update({"no_control_per_interval": row["reference_collided"] / steps, "no_control_per_interval_lo": lo,
                    "no_control_per_interval_hi": hi, "no_control_intervals": steps,
                    "p_8_44": rows[0]["p_8_44"],
                    "p_8_44_text_v12": rows[0].get("p_8_44_text_v12", math.nan),
                    "p_static_straight": float(np.mean([r["reference_p_static"] for r in rows])),
                    "mean_time_reached": float(np.mean([r["time"] for r in rows if r["outcome"] == "reached"]))
                    if row["reached"] else math.nan,
                    "left_area": int(sum(r["left_area"] for r in rows)),
                    "reference_left_area": int(sum(r["reference_left_area"] for r in rows)),
                    "fallback_decisions": int(sum(r["fallbacks"] for r in rows)),
                    "decisions": int(sum(r["steps"] for r in rows))})
        table.append(row)
    return table


# the header columns by which ``figures collisions`` recognises a CSV it wrote (--csv is replaced)
COLLISION_COLUMNS = {"N", "p_controlled", "p_no_control", "p_8_44"}


def collision_study(folders: list[Path], png: Path, csv_path: Path) -> tuple[Path, Path]:
    """Fig. 8.5: the table (controlled vs no-control with 95% intervals, (8.44), timeouts) and a bar
    chart of the collision rates with their intervals; writes ``csv_path`` (one row per N)."""
    table = sorted(collision_table(folders), key=lambda r: r["N"])
    plt = pyplot()
    fig = plt.figure(figsize=(11, 5.2))
    ax = fig.add_axes([0.07, 0.12, 0.45, 0.78])
    x = np.arange(len(table))
    w = 0.27
    ctl = ("composed control (8.38), V_o - T_o" if table[0]["obstacle_value"] == "hazard"
           else "composed control (8.38)")
    for off, key, color, label in ((-w, "p_controlled", "tab:blue", ctl),
                                   (0.0, "p_no_control", "tab:gray", "no control (straight), per run"),
                                   (w, "p_8_44", "tab:orange", "(8.44), per interval")):
        vals = np.array([r[key] for r in table]) * 100
        ax.bar(x + off, vals, w, color=color, label=label)
        if key != "p_8_44":
            lo = np.array([r[f"{key}_lo"] for r in table]) * 100
            hi = np.array([r[f"{key}_hi"] for r in table]) * 100
            ax.errorbar(x + off, vals, yerr=[np.maximum(vals - lo, 0), np.maximum(hi - vals, 0)], fmt="none", ecolor="k", capsize=3, lw=1)
    ax.set_xticks(x, [f"N = {r['N']}" for r in table])
    ax.set_ylabel("collision probability (%)")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"{table[0]['runs']} runs per N, 95% Wilson intervals", fontsize=9)
    tx = fig.add_axes([0.55, 0.12, 0.44, 0.78])
    tx.axis("off")

    def pct(r, key):
        return f"{100 * r[key]:.1f}\n[{100 * r[key + '_lo']:.1f}, {100 * r[key + '_hi']:.1f}]"

    cells = [[f"{r['N']}", pct(r, "p_controlled"), pct(r, "p_no_control"), f"{100 * r['p_8_44']:.1f}",
              f"{100 * r['no_control_per_interval']:.2f}", f"{r['timeout']}", f"{r['left_area']}"] for r in table]
    t = tx.table(cellText=cells, colLabels=["N", "control\n%", "no control\n% per run", "(8.44)\n%",
                                            "no control\n% / interval", "control\ntimeouts", "control\nleft area"],
                 loc="upper center", cellLoc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(8)
    t.scale(1.0, 2.6)
    tx.set_title("Fig. 8.5: collision probability (%)", fontsize=10)
    tx.text(0.0, 0.02, "control: until reached (r_w <= R_min), collided (r_o <= d) or the time limit;\n"
            "no control: straight (u = 0) for r_w(0) / v on the same world and noise;\n"
            "(8.44): N pi ((R_min + d) + v12 DT)^2 / A from the parameters, per sample interval DT;\n"
            "the text's table: control 1.3, 5.8, 15.9 %; (8.44) 4.4, 8.7, 17.4 %.",
            fontsize=7.5, va="bottom", transform=tx.transAxes)
    png.parent.mkdir(parents=True, exist_ok=True)
    save_png(fig, png)
    plt.close(fig)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    save_rows(csv_path, table)
    return png, csv_path
