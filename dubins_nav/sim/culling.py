"""Finding the obstacles near the UAV, and swept collision checks over one sample interval.

The composed controllers only need the obstacles within the obstacle table's range (the others
contribute their far-field value, ``control.composition``), and the event check only those that
could be reached within the step. ``ObstacleIndex`` answers "which obstacles lie within R of this
point" once per step:

- ``kdtree``: a ``scipy.spatial.cKDTree`` on the obstacles' positions (rebuilt each step, as the
  obstacles move), ``query_ball_point``;
- ``scan``: one vectorised distance pass over all obstacles (O(N) numpy, once per step);
- ``none``: no culling: every obstacle is returned and the controller evaluates all of them (the
  baseline for the speed-up; the far ones then get their far-field value explicitly).
"""

from __future__ import annotations

import numpy as np

CULLING = ("kdtree", "scan", "none")


class ObstacleIndex:
    """The obstacles at ``xy`` (N, 2), indexed by ``method`` (one of CULLING)."""

    def __init__(self, xy: np.ndarray, method: str = "kdtree"):
        if method not in CULLING:
            raise ValueError(f"culling must be one of {CULLING}, not {method!r}")
        self.xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        self.method = method
        self._tree = None
        if method == "kdtree" and len(self.xy):
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self.xy)

    def within(self, point, radius: float) -> np.ndarray:
        """Sorted indices of the obstacles within ``radius`` of ``point`` (x, y); with method
        ``none``, all indices."""
        n = len(self.xy)
        if n == 0:
            return np.zeros(0, dtype=np.int64)
        if self.method == "none":
            return np.arange(n)
        if self.method == "kdtree":
            return np.sort(np.asarray(self._tree.query_ball_point(point, radius), dtype=np.int64))
        d2 = (self.xy[:, 0] - point[0]) ** 2 + (self.xy[:, 1] - point[1]) ** 2
        return np.flatnonzero(d2 <= radius * radius)


def first_contact(d0: np.ndarray, d1: np.ndarray, radius: float) -> np.ndarray:
    """Earliest fraction tau in [0, 1] at which the linear relative motion d(tau) = d0 + tau (d1 -
    d0) (arrays (..., 2)) comes within ``radius`` of the origin; nan where it does not."""
    d0 = np.asarray(d0, dtype=float)
    e = np.asarray(d1, dtype=float) - d0
    a = (e * e).sum(axis=-1)
    b = 2.0 * (d0 * e).sum(axis=-1)
    c = (d0 * d0).sum(axis=-1) - radius * radius
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    hit = (disc >= 0) & (a > 0) & (tau >= 0) & (tau <= 1)
    return np.where(c <= 0, 0.0, np.where(hit, tau, np.nan))


def swept_contact(path: np.ndarray, start: np.ndarray, end: np.ndarray, radius: float) -> np.ndarray:
    """Earliest contact time fraction in [0, 1] of the step, per object (M,), nan where none.

    ``path`` (S+1, 2): the UAV's positions at S+1 equally spaced instants of the step (exact arc
    points), joined by chords; ``start``, ``end`` (M, 2): the objects' positions at the step's ends,
    moving linearly in between. Contact: distance <= ``radius``."""
    path = np.asarray(path, dtype=float)
    start = np.asarray(start, dtype=float).reshape(-1, 2)
    end = np.asarray(end, dtype=float).reshape(-1, 2)
    s = len(path) - 1
    f = (np.arange(s + 1) / s)[:, None, None]
    rel = start[None] + f * (end - start)[None] - path[:, None, :]      # (S+1, M, 2)
    tau = first_contact(rel[:-1], rel[1:], radius)                       # (S, M)
    hit = ~np.isnan(tau)
    first = np.argmax(hit, axis=0)
    cols = np.arange(len(start))
    return np.where(hit.any(axis=0), (first + tau[first, cols]) / s, np.nan)
