"""Chapter 10 geometry: buildings as boxes, their shadows on the UAV's plane, shadow obstacles
(``shadows``: shapely / numpy); ``compiled``: the same shadows to the bits, compiled (numba) for
the urban scenario's step loop."""

from .buildings import Building, BuildingConfig, buildings_from_config
from .shadows import Shadows, compute_shadows, in_any_shadow, shadow_obstacles

__all__ = ["Building", "BuildingConfig", "Shadows", "buildings_from_config", "compute_shadows",
           "in_any_shadow", "shadow_obstacles"]
