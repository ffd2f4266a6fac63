"""Chapter 10 geometry: buildings as boxes, their shadows on the UAV's plane, shadow obstacles."""

from .buildings import Building, BuildingConfig, buildings_from_config
from .shadows import Shadows, compute_shadows, in_any_shadow, shadow_obstacles

__all__ = ["Building", "BuildingConfig", "Shadows", "buildings_from_config", "compute_shadows",
           "in_any_shadow", "shadow_obstacles"]
