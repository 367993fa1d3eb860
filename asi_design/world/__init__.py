"""The world: a plan rasterised into a :class:`Grid`, with occupants' shortest paths to every goal.

:mod:`~asi_design.world.raster` draws the plan into cell layers, :mod:`~asi_design.world.navigation`
solves the distance and next-hop fields, :mod:`~asi_design.world.building` makes the building a
graph of rooms, corridor segments, doors, exits and hiding places (:func:`building_graph`), which
occupants reason over, :mod:`~asi_design.world.build` caches grid and fields per configuration
(:func:`build_world`), :mod:`~asi_design.world.check` is the design check every command runs
before it simulates (:func:`design_check`), :mod:`~asi_design.world.generate` makes procedural
office plans, and :mod:`~asi_design.world.ascii` tiny worlds drawn as text (tests, examples).
"""

from asi_design.world.build import build_world, clear_world_cache, walking_distance, world_cache_info
from asi_design.world.building import building_graph, exit_catchment
from asi_design.world.check import DesignCheck, design_check, reachability_issues
from asi_design.world.generate import generate_plan
from asi_design.world.grid import Grid, NavFields
from asi_design.world.navigation import compute_fields, walk_graph
from asi_design.world.raster import rasterize

__all__ = [
    "DesignCheck",
    "Grid",
    "NavFields",
    "build_world",
    "building_graph",
    "clear_world_cache",
    "compute_fields",
    "design_check",
    "exit_catchment",
    "generate_plan",
    "rasterize",
    "reachability_issues",
    "walk_graph",
    "walking_distance",
    "world_cache_info",
]
