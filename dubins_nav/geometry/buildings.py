"""Buildings as 3-D boxes (section 10.3): a rectangular footprint, possibly rotated, and a height.

A building is described to the shadow computation by its sample points ``[x_k, y_k, h_k]``
(10.14): the corners of the box between the heights ``h_min`` and ``min(height, h)``. For a
convex box the shadow (10.15) is the perspective image of that slab, whose convex hull is spanned
by the images of its 8 corners (a perspective map sends segments to segments), so points sampled
along the edges, as the text does for a general 3-D map, add no hull vertex (tested).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import Invalid, spec


@dataclass(frozen=True)
class BuildingConfig:
    """One building: footprint centre (m), size along its own axes (m), height (m), yaw (rad)."""

    x: float = spec(help="footprint centre x (m)")
    y: float = spec(help="footprint centre y (m)")
    width: float = spec(gt=0, help="footprint size along the building's own x axis (m)")
    length: float = spec(gt=0, help="footprint size along the building's own y axis (m)")
    height: float = spec(gt=0, help="roof height above the ground (m)")
    yaw: float = spec(0.0, help="rotation of the footprint from the world x axis (radians)")


@dataclass(frozen=True)
class Building:
    """A box: ``footprint`` (4, 2) corners counter-clockwise (m) and ``height`` (m)."""

    footprint: np.ndarray
    height: float

    @classmethod
    def from_config(cls, b: BuildingConfig) -> Building:
        c, s = math.cos(b.yaw), math.sin(b.yaw)
        local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float) * [b.width / 2, b.length / 2]
        rot = np.array([[c, -s], [s, c]])
        return cls(local @ rot.T + [b.x, b.y], float(b.height))

    def points(self, h: float, h_min: float, edge_samples: int = 0) -> np.ndarray:
        """The sample points ``[x_k, y_k, h_k]`` (K, 3) of (10.14): the slab's 8 corners at heights
        h_min and min(height, h), plus ``edge_samples`` points along each of its 12 edges.

        Heights above the plane h do not occlude it (a sight line from the plane to the ground
        never rises above h), hence the cut at min(height, h). Empty (0, 3) when the roof is
        not above h_min."""
        top = min(self.height, h)
        if top <= h_min:
            return np.zeros((0, 3))
        fp = self.footprint
        corners = np.vstack([np.column_stack([fp, np.full(4, z)]) for z in (h_min, top)])
        if edge_samples <= 0:
            return corners
        t = (np.arange(1, edge_samples + 1) / (edge_samples + 1))[:, None]
        edges = [(k, (k + 1) % 4) for k in range(4)]
        edges = edges + [(a + 4, b + 4) for a, b in edges] + [(k, k + 4) for k in range(4)]
        extra = [corners[a] + t * (corners[b] - corners[a]) for a, b in edges]
        return np.vstack([corners] + extra)


def buildings_from_config(configs) -> list[Building]:
    """Buildings from their configs (a tuple of BuildingConfig)."""
    return [Building.from_config(b) for b in configs]


def check_buildings(key: str, buildings, h: float, h_min: float) -> None:
    """At least one building and every roof above h_min (else it casts no shadow: a typo)."""
    if not 0 < h_min < h:
        raise Invalid(key, f"expected 0 < h_min < altitude h (got h_min = {h_min:g}, h = {h:g})")
    for i, b in enumerate(buildings):
        if b.height <= h_min:
            raise Invalid(f"{key}[{i}].height", f"got {b.height:g}; expected a roof above h_min = {h_min:g}")
