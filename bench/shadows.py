"""Shadow benchmark: one control step's shadow work (10.14)-(10.15) for the 11 buildings of
configs/ch10_urban.yaml (images, convex hulls, shadow obstacles at one-diameter spacing within
reach, the UAV's in-shadow test), vectorised against a naive per-point Python reference, in this
one process, at target positions along the street path. Both give the same obstacles.

Usage: .venv/bin/python bench/shadows.py [--steps 2000] [--spacing 10] [--out results/bench_shadows.csv]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import yaml

from results import write_csv  # bench/results.py (the script's folder is on sys.path)
ROOT = Path(__file__).resolve().parents[1]


def naive_step(buildings, h, h_min, target, uav, spacing, reach):
    """Per-point Python: project each point, hull (Qhull) per building, walk each edge point by
    point, test each obstacle against every half-plane of every shadow in loops."""
    from scipy.spatial import ConvexHull

    hulls = []
    for b in buildings:
        pts = []
        for x, y, hk in b.points(h, h_min):
            f = h / hk
            pts.append((target[0] + f * (x - target[0]), target[1] + f * (y - target[1])))
        hull = ConvexHull(np.array(pts))
        hulls.append(([pts[i] for i in hull.vertices], [tuple(e) for e in hull.equations]))

    def inside(p, eqs, strict):
        for a, bb, c in eqs:
            v = a * p[0] + bb * p[1] + c
            if (v >= -1e-6) if strict else (v > 1e-6):
                return False
        return True

    obs = []
    for verts, _ in hulls:
        for k in range(len(verts)):
            (x0, y0), (x1, y1) = verts[k], verts[(k + 1) % len(verts)]
            n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / spacing - 1e-9))
            for i in range(n):
                p = (x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n)
                if math.hypot(p[0] - target[0], p[1] - target[1]) > reach + 1e-9:
                    continue
                if any(inside(p, eqs, True) for _, eqs in hulls):
                    continue
                obs.append(p)
    in_shadow = any(inside(uav, eqs, False) for _, eqs in hulls)
    return obs, in_shadow


def main() -> None:
    from dubins_nav import config
    from dubins_nav.geometry import BuildingConfig, buildings_from_config, compute_shadows, shadow_obstacles

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs/ch10_urban.yaml"))
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--spacing", type=float, default=10.0, help="obstacle diameter (m)")
    ap.add_argument("--out", default=str(ROOT / "results/bench_shadows.csv"))
    a = ap.parse_args()
    raw = yaml.safe_load(Path(a.config).read_text())
    blds = buildings_from_config([config.build(BuildingConfig, b, a.config, f"buildings[{i}]")
                                  for i, b in enumerate(raw["buildings"])])
    h, h_min, reach = float(raw["altitude"]), float(raw["h_min"]), float(raw["reach"])
    path = np.array(raw["target"]["path"], dtype=float)
    # target positions along the path, the UAV 50 m away at varying bearings
    seg = np.linspace(0, len(path) - 1, a.steps, endpoint=False)
    k = seg.astype(int)
    targets = path[k] + (seg - k)[:, None] * (path[k + 1] - path[k])
    ang = np.linspace(0, 40 * np.pi, a.steps)
    uavs = targets + 50.0 * np.column_stack([np.cos(ang), np.sin(ang)])
    stacked = np.stack([b.points(h, h_min) for b in blds])

    def fast(i):
        s = compute_shadows(stacked, targets[i], h)
        return shadow_obstacles(s, a.spacing, reach), bool(s.contains(uavs[i]))

    fast(0)
    rows, n_obs = [], 0
    for name, fn in (("vectorised", fast),
                     ("naive", lambda i: naive_step(blds, h, h_min, targets[i], uavs[i], a.spacing, reach))):
        t0 = time.perf_counter()
        out = [fn(i) for i in range(a.steps)]
        sec = time.perf_counter() - t0
        if name == "vectorised":
            ref, n_obs = out, sum(len(o[0]) for o in out)
        else:
            for (o1, s1), (o2, s2) in zip(ref, out):
                o2 = np.array(o2).reshape(-1, 2)
                key1, key2 = (sorted(map(tuple, np.round(o, 6))) for o in (o1, o2))
                assert s1 == s2 and key1 == key2, "the vectorised and naive shadow obstacles differ"
        rows.append({"method": name, "buildings": len(blds), "steps": a.steps, "seconds": sec,
                     "ms_per_step": 1e3 * sec / a.steps, "mean_obstacles": n_obs / a.steps})
    # the hull calls alone (the part Qhull does), for the breakdown
    from scipy.spatial import ConvexHull
    t0 = time.perf_counter()
    for i in range(a.steps):
        for b in range(len(blds)):
            ConvexHull(stacked[b, :, :2])
    rows.append({"method": "qhull calls only", "buildings": len(blds), "steps": a.steps,
                 "seconds": time.perf_counter() - t0,
                 "ms_per_step": 1e3 * (time.perf_counter() - t0) / a.steps, "mean_obstacles": ""})
    base = rows[1]["ms_per_step"]
    for r in rows:
        r["speedup_vs_naive"] = base / r["ms_per_step"]
        print(f"{r['method']:17} {r['ms_per_step']:8.3f} ms/step  x{r['speedup_vs_naive']:6.1f} vs naive")
    print(f"mean obstacles per step: {n_obs / a.steps:.1f}; budget of a 0.1 s control step: 100 ms")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out)  # bench/results.py: + date, commit, machine
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
