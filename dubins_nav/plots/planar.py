"""Maps of (r, phi) tables projected onto the plane (Figs. 5.2-5.4, 8.2, 8.3).

The object (waypoint or obstacle) sits at the origin and the vehicle, heading +x, is placed at
each point p = (x, y) of the plane: r = |p| and phi = atan2(-y, -x) (the bearing *to* the object
relative to the heading, docs/model.md#bearing-to-the-object), as the captions of Figs. 8.2 and 8.3 describe
("various UAVs pointing towards the right"). Values are read by nearest cell; points beyond
R_max or inside R_min are left blank.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .output import save_csv, save_png


def project(grid, values: np.ndarray, n: int = 301) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X, Y, V) on an n x n mesh over [-R_max, R_max]^2: V = values at the vehicle's (r, phi)
    for a vehicle at (X, Y) heading +x, NaN outside [R_min, R_max]."""
    r_ax = grid.axes[0]
    s = np.linspace(-r_ax.hi, r_ax.hi, n)
    X, Y = np.meshgrid(s, s, indexing="xy")
    R = np.hypot(X, Y)
    PHI = np.arctan2(-Y, -X)
    V = grid.lookup(np.asarray(values, dtype=float), np.stack([R, PHI], axis=-1), method="nearest")
    V = np.where((R >= r_ax.lo) & (R <= r_ax.hi), V, np.nan)
    return X, Y, V


def _write_csv(path: Path, X, Y, V, name: str) -> Path:
    return save_csv(path, {"x": X, "y": Y, "r": np.hypot(X, Y), "phi_rad": np.arctan2(-Y, -X), name: V})


def _vehicles(ax, rmax):
    """A few vehicles pointing right, as in Figs. 8.2 and 8.3."""
    for x, y in ((-0.6 * rmax, 0.0), (-0.45 * rmax, 0.45 * rmax), (-0.45 * rmax, -0.45 * rmax), (0.6 * rmax, 0.0)):
        ax.annotate("", xy=(x + 0.1 * rmax, y), xytext=(x, y),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.5))


def planar_map(table, out_png: Path, dataset: str = "value", title: str | None = None,
               label: str | None = None, log: bool = False) -> tuple[Path, Path]:
    """PNG of ``dataset`` projected onto the plane, plus the CSV behind it; ``log``: a log colour
    scale over [max * 1e-6, max] (for hazards spanning decades)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    grid = table.grid
    X, Y, V = project(grid, table.array(dataset))
    csv = _write_csv(out_png.with_suffix(".csv"), X, Y, V, dataset)
    rmax = grid.axes[0].hi
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    finite = V[np.isfinite(V)]
    if log and finite.size and finite.max() > 0:
        from matplotlib.colors import LogNorm

        top = float(finite.max())
        shown = np.clip(V, top * 1e-6, None)
        pc = ax.pcolormesh(X, Y, shown, shading="auto", cmap="viridis", norm=LogNorm(top * 1e-6, top))
        ax.contour(X, Y, shown, levels=top * 10.0 ** np.arange(-5, 0), colors="w", linewidths=0.5, alpha=0.7)
        finite = finite[:0]
    else:
        vmax = np.quantile(finite, 0.995) if finite.size else None
        pc = ax.pcolormesh(X, Y, V, shading="auto", cmap="viridis", vmax=vmax)
    if finite.size and finite.max() > finite.min():
        ax.contour(X, Y, V, levels=np.linspace(finite.min(), vmax, 12)[1:-1], colors="w",
                   linewidths=0.5, alpha=0.7)
    fig.colorbar(pc, ax=ax, label=label or dataset)
    ax.plot(0, 0, "o", color="r", ms=5)
    _vehicles(ax, rmax)
    ax.set_aspect("equal")
    ax.set_xlabel("x (object at the origin; vehicle heading +x)")
    ax.set_ylabel("y")
    ax.set_title(title or f"{table.problem}: {dataset}")
    fig.tight_layout()
    save_png(fig, out_png)
    plt.close(fig)
    return out_png, csv


def control_regions(table, out_png: Path, title: str | None = None) -> tuple[Path, Path]:
    """Fig. 5.2: the stored control of the deterministic waypoint table projected onto the plane,
    with the switching curves of (5.15)-(5.20): the turning circles r = 2 rho sin(+-phi) (centres
    (0, -+rho) in this projection) and S_0 (phi = 0: the vehicle behind the waypoint)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Circle

    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    grid = table.grid
    X, Y, U = project(grid, table.array("control"))
    csv = _write_csv(out_png.with_suffix(".csv"), X, Y, U, "control")
    rho = float(table.attrs["rho_min"])
    umax = float(np.nanmax(np.abs(U)))
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    pc = ax.pcolormesh(X, Y, U, shading="auto", vmin=-umax, vmax=umax,
                       cmap=ListedColormap(["tab:blue", "white", "tab:orange"]))
    cb = fig.colorbar(pc, ax=ax, ticks=[-umax * 2 / 3, 0, umax * 2 / 3])
    cb.ax.set_yticklabels([f"-u_max ({-umax:g})", "0", f"+u_max ({umax:g})"])
    for cy in (-rho, rho):
        ax.add_patch(Circle((0, cy), rho, fill=False, color="k", lw=1.5))
    rmax = grid.axes[0].hi
    ax.plot([-rmax, 0], [0, 0], color="k", lw=1.5)
    # y > 0 is phi < 0 (waypoint on the vehicle's right): C_+ above, C_- below
    ax.text(1.1 * rho, rho, "C$_+$ (+u)", fontsize=9)
    ax.text(1.1 * rho, -rho, "C$_-$ (-u)", fontsize=9)
    ax.text(-0.7 * rmax, 0.5 * rmax, "S$_-$ (-u)", fontsize=9)
    ax.text(-0.7 * rmax, -0.5 * rmax, "S$_+$ (+u)", fontsize=9)
    ax.text(-0.95 * rmax, 0.03 * rmax, "S$_0$ (0)", fontsize=9)
    ax.plot(0, 0, "o", color="r", ms=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x (waypoint at the origin; vehicle heading +x)")
    ax.set_ylabel("y")
    ax.set_title(title or "control regions and switching curves of (5.15)")
    fig.tight_layout()
    save_png(fig, out_png)
    plt.close(fig)
    return out_png, csv
