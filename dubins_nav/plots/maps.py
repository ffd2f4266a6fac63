"""Maps of relative (r, phi, alpha) tables in the other vehicle's frame (Figs. 4.2, 4.3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .output import save_csv, save_png


def over_heading(grid, values: np.ndarray, reduce=np.min) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each distance r and direction psi = phi - alpha, ``reduce`` of ``values`` over the
    controlled vehicle's heading (alpha, with phi = psi + alpha; (4.31) with the minimum).

    The controlled vehicle then sits at ``-r (cos psi, sin psi)`` in the frame of the other one
    (at the origin, heading +x). Returns (r (n_r,), psi (n_psi,), reduced values (n_r, n_psi)).
    """
    r_ax, phi_ax, alpha_ax = grid.axes
    r, psi, alpha = r_ax.coords(), phi_ax.coords(), alpha_ax.coords()
    R, P, A = np.meshgrid(r, psi, alpha, indexing="ij")
    pts = np.stack([R, phi_ax.wrap(P + A), A], axis=-1)
    vals = grid.lookup(values, pts, method="nearest")
    return r, psi, reduce(vals, axis=2)


def relative_min_map(table, out_png: Path, dataset: str = "time", group: str = "/",
                     title: str | None = None) -> tuple[Path, Path]:
    """Write a PNG map of ``min over heading`` of a relative table plus the CSV behind it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    values = np.asarray(table.array(dataset, group), dtype=float)
    r, psi, vmin = over_heading(table.grid, values)
    R, PSI = np.meshgrid(r, psi, indexing="ij")
    X, Y = -R * np.cos(PSI), -R * np.sin(PSI)
    csv = save_csv(out_png.with_suffix(".csv"), {"r": R, "psi_rad": PSI, "x": X, "y": Y, f"min_{dataset}": vmin})

    shown = np.where(np.isfinite(vmin), vmin, np.nan)
    # close the circle for plotting
    Xc, Yc, Sc = (np.concatenate([a, a[:, :1]], axis=1) for a in (X, Y, shown))
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    pc = ax.pcolormesh(Xc, Yc, Sc, shading="gouraud", cmap="viridis")
    finite = shown[np.isfinite(shown)]
    if finite.size and finite.max() > finite.min():
        levels = np.linspace(finite.min(), np.quantile(finite, 0.98), 10)
        ax.contour(Xc, Yc, Sc, levels=levels, colors="w", linewidths=0.6, alpha=0.7)
    fig.colorbar(pc, ax=ax, label=f"min over heading of {dataset}" + (" (s)" if dataset == "time" else ""))
    rmax = r.max()
    ax.annotate("", xy=(0.12 * rmax, 0), xytext=(-0.04 * rmax, 0),
                arrowprops=dict(arrowstyle="-|>", color="r", lw=2))
    ax.plot(0, 0, "o", color="r", ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (other vehicle's frame)")
    ax.set_ylabel("y")
    ax.set_title(title or f"{table.problem}: min over own heading of {dataset}")
    fig.tight_layout()
    save_png(fig, out_png)
    plt.close(fig)
    return out_png, csv


def avoid_map(table, out_png: Path, group: str = "blue") -> tuple[Path, Path]:
    """Fig. 7.5: the avoidance set projected on the plane of the other vehicle's frame, as the
    fraction of the controlled vehicle's headings from which each position is avoided; the
    tail sector and the collision disc drawn. Writes the PNG and the CSV behind it."""
    import matplotlib
    import yaml

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Wedge

    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    avoid = np.asarray(table.array("avoid", group), dtype=float)
    r, psi, frac = over_heading(table.grid, avoid, np.mean)
    Rg, PSI = np.meshgrid(r, psi, indexing="ij")
    X, Y = -Rg * np.cos(PSI), -Rg * np.sin(PSI)
    csv = save_csv(out_png.with_suffix(".csv"), {"r": Rg, "psi_rad": PSI, "x": X, "y": Y,
                                                 "fraction_of_headings_avoided": frac})

    cfg = (yaml.safe_load(table.attrs.get("config_yaml", "")) or {}).get("model", {}).get("tail", {})
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    Xc, Yc, Fc = (np.concatenate([a, a[:, :1]], axis=1) for a in (X, Y, frac))
    pc = ax.pcolormesh(Xc, Yc, Fc, shading="gouraud", cmap="Greys", vmin=0, vmax=1)
    fig.colorbar(pc, ax=ax, label="fraction of own headings in the avoidance set")
    if cfg:
        deg = np.degrees(cfg["phi_max"])
        ax.add_patch(Wedge((0, 0), cfg["r_max"], 180 - deg, 180 + deg, width=cfg["r_max"] - cfg["r_min"],
                           color="tab:green", alpha=0.8, label="tail sector"))
        ax.add_patch(Circle((0, 0), cfg["r_min"], color="tab:red", alpha=0.9, label="collision disc"))
    # zoom on the set: it sits within a few tail lengths of the other vehicle
    reach = Rg[frac > 0].max() if np.any(frac > 0) else r.max()
    lim = min(1.05 * r.max(), max(0.3, 1.3 * reach))
    ax.annotate("", xy=(0.15 * lim, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", color="r", lw=2))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x (other vehicle's frame)")
    ax.set_ylabel("y")
    attrs = table.group_attrs.get(group, {})
    passes = attrs.get("avoidance_passes", "?")
    ax.set_title(f"avoidance set ({passes} passes, {attrs.get('avoid_fraction', float('nan')):.1%} of cells)")
    if cfg:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save_png(fig, out_png)
    plt.close(fig)
    return out_png, csv
