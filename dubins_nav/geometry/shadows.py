"""Shadows of buildings on the UAV's plane and the obstacles that describe them (section 10.3).

A UAV at altitude h sees the target T = (x_T, y_T, 0) on the ground unless the sight line meets a
building. A building point s_k above T (10.14) hides every plane point on the line from T through
it, at v_k = T + (h / h_k) s_k (10.15); the shadow S_b of a convex building is the convex hull of
the images of its points (Fig. 10.3b). The hulls of all buildings come from one vectorised call
of shapely (GEOS): 11 hulls in about 0.08 ms, where 11 scipy.spatial.ConvexHull (Qhull) calls take
about 0.5 ms, most of a control step's shadow budget (bench/shadows.py). Each hull edge gives a
half-plane (unit outward normal n, offset c: n . p + c <= 0 inside), for a vectorised
point-in-shadow test with distances in metres.

The shadow-describing obstacles (Fig. 10.3c) sit at the hull vertices and at equal steps of at
most one obstacle diameter along the hull edges, within ``reach`` of the target; any that lie in
the interior of a shadow (of another building, where shadows overlap) are dropped, so merged
shadows are described by their outer boundary only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

EPS = 1e-6  # m: points this close to a hull edge count as on it (closed test) / not interior
HULL_TOL = 1e-9  # m: hull vertices this close to the chord of their neighbours are dropped (simplify)


@dataclass(frozen=True)
class Shadows:
    """The shadows for one target position.

    ``equations``: (B, F, 3) hull half-planes, rows (n_x, n_y, c) with n . p + c <= 0 inside,
    padded with (0, 0, -1) (always satisfied) to the largest edge count F;
    ``edge_a``, ``edge_b``: (E, 2) every hull edge's first and second vertex, counter-clockwise,
    shadow after shadow, and ``edge_of`` (E,) its shadow; ``target``: (2,) the target (m)."""

    equations: np.ndarray
    edge_a: np.ndarray
    edge_b: np.ndarray
    edge_of: np.ndarray
    target: np.ndarray

    @property
    def count(self) -> int:
        return len(self.equations)

    @property
    def hulls(self) -> tuple[np.ndarray, ...]:
        """Per shadow its hull vertices (n_b, 2), counter-clockwise (m)."""
        n_b = np.bincount(self.edge_of, minlength=self.count)
        return tuple(np.split(self.edge_a, np.cumsum(n_b)[:-1]))

    def signed(self, points) -> np.ndarray:
        """Per point and shadow, the largest half-plane value: <= 0 inside (m). Shape (..., B)."""
        p = np.asarray(points, dtype=float)
        eq = self.equations
        if self.count == 0:
            return np.full(p.shape[:-1] + (0,), np.inf)
        flat = p.reshape(-1, 2)
        d = flat @ eq[:, :, :2].reshape(-1, 2).T + eq[:, :, 2].ravel()
        return d.reshape(len(flat), eq.shape[0], eq.shape[1]).max(axis=-1).reshape(p.shape[:-1] + (eq.shape[0],))

    def contains(self, points) -> np.ndarray:
        """True where a point (..., 2) lies in some shadow, boundary included. Shape (...)."""
        return in_any_shadow(self, points)


def project(points: np.ndarray, target, h: float) -> np.ndarray:
    """(10.14)-(10.15): plane images v_k (..., 2) at altitude ``h`` of building points (..., 3)
    [x_k, y_k, h_k] (h_k > 0) seen from the ground target ``target`` (2,)."""
    p = np.asarray(points, dtype=float)
    t = np.asarray(target, dtype=float)
    s = p[..., :2] - t  # the horizontal part of s_k (10.14)
    return t + (h / p[..., 2:3]) * s


def compute_shadows(points: np.ndarray | list[np.ndarray], target, h: float) -> Shadows:
    """The shadow of each building for target ``target`` (2,) on the plane at altitude ``h`` (m).

    ``points``: per building its sample points [x_k, y_k, h_k], as one (B, K, 3) array (every
    building sampled alike: one vectorised projection) or a list of (K_b, 3) arrays."""
    if isinstance(points, np.ndarray):
        counts = np.full(points.shape[0], points.shape[1] if points.ndim == 3 else 0)
        flat = points.reshape(-1, 3)
    else:
        pts = [p for p in points if len(p)]
        counts = np.array([len(p) for p in pts], dtype=np.int64)
        flat = np.vstack(pts) if pts else np.zeros((0, 3))
    t = np.asarray(target, dtype=float)
    if flat.size == 0:
        none = np.zeros((0, 2))
        return Shadows(np.zeros((0, 1, 3)), none, none, np.zeros(0, dtype=np.int64), t)
    images = project(flat, t, h)
    owner = np.repeat(np.arange(len(counts)), counts)
    hull = shapely.convex_hull(shapely.multipoints(images, indices=owner))
    # GEOS keeps vertices that are collinear up to rounding (edge samples, Fig. 10.3a): drop them
    hull = shapely.orient_polygons(shapely.simplify(hull, HULL_TOL, preserve_topology=False),
                                   exterior_cw=False)
    ring, which = shapely.get_coordinates(hull, return_index=True)  # closed rings, counter-clockwise
    same = which[:-1] == which[1:]
    a, b, edge_of = ring[:-1][same], ring[1:][same], which[:-1][same]
    e = b - a
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]  # outward
    n_b = np.bincount(edge_of, minlength=len(counts))
    first = np.cumsum(n_b) - n_b
    equations = np.zeros((len(counts), max(int(n_b.max()), 1), 3))
    equations[:, :, 2] = -1.0
    pos = np.arange(len(edge_of)) - first[edge_of]
    equations[edge_of, pos, :2] = n
    equations[edge_of, pos, 2] = -(n * a).sum(axis=1)
    return Shadows(equations, a, b, edge_of, t)


def in_any_shadow(shadows: Shadows, points, eps: float = EPS) -> np.ndarray:
    """True where a point (..., 2) is in the union of the shadows (closed: edges count)."""
    s = shadows.signed(points)
    return (s <= eps).any(axis=-1)


def shadow_obstacles(shadows: Shadows, spacing: float, reach: float, eps: float = EPS) -> np.ndarray:
    """The shadow-describing obstacle centres (N, 2) (m), Fig. 10.3c.

    Along every hull edge, points at equal steps no longer than ``spacing`` (one obstacle
    diameter) from the edge's first vertex, so the vertices are obstacles; those farther than
    ``reach`` from the target, and those in the interior of any shadow (overlaps), are dropped."""
    if shadows.count == 0:
        return np.zeros((0, 2))
    a, b = shadows.edge_a, shadows.edge_b
    # the whole edge's steps (anchored at its first vertex, so obstacles do not slide along an
    # edge as the reach disc moves), of which those inside the disc are kept
    n = np.maximum(np.ceil(np.hypot(*(b - a).T) / spacing - 1e-9).astype(np.int64), 1)
    t0, t1 = _clip_to_disc(a, b, shadows.target, reach)
    i0 = np.ceil(t0 * n - 1e-9).astype(np.int64)
    i1 = np.minimum(np.floor(t1 * n + 1e-9).astype(np.int64), n - 1)
    count = np.maximum(i1 - i0 + 1, 0)
    edge = np.repeat(np.arange(len(a)), count)
    step = np.repeat(i0, count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    t = step / n[edge]
    pts = a[edge] + t[:, None] * (b - a)[edge]
    interior = (shadows.signed(pts) < -eps).any(axis=-1)
    return pts[~interior]


def _clip_to_disc(a: np.ndarray, b: np.ndarray, c, R: float) -> tuple[np.ndarray, np.ndarray]:
    """Parameter interval [t0, t1] of segments a + t (b - a), t in [0, 1], inside the disc |p - c|
    <= R (t1 <= t0 when the segment misses it)."""
    d = b - a
    f = a - np.asarray(c, dtype=float)
    A = (d * d).sum(axis=1)
    B = 2.0 * (f * d).sum(axis=1)
    C = (f * f).sum(axis=1) - R * R
    disc = B * B - 4.0 * A * C
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(A > 0, (-B - root) / (2.0 * A), -np.inf)
        hi = np.where(A > 0, (-B + root) / (2.0 * A), np.inf)
    lo, hi = np.maximum(lo, 0.0), np.minimum(hi, 1.0)
    miss = disc < 0
    return np.where(miss, 1.0, lo), np.where(miss, 0.0, hi)
