"""The plan: :class:`FloorPlan`, the single intermediate form, its checks, summary and diff.

Everything after ``io`` reads a :class:`FloorPlan`: shapely geometry in metres, z-up, one
storey, with tagged exits, doors, hiding places, obstacles and design elements as data.
"""

from asi_design.plan.checks import check_plan, deferred_validation, ibc_occupant_limit, register_checker, require_valid
from asi_design.plan.diff import plan_differences
from asi_design.plan.floorplan import (
    EXIT,
    MAIN_ENTRANCE,
    Door,
    ElementSpec,
    Exit,
    FloorPlan,
    HidingPlace,
    Obstacle,
    Spawn,
    Wall,
)
from asi_design.plan.spawn import default_spawn, with_default_spawn
from asi_design.plan.summary import summary

__all__ = [
    "EXIT",
    "MAIN_ENTRANCE",
    "Door",
    "ElementSpec",
    "Exit",
    "FloorPlan",
    "HidingPlace",
    "Obstacle",
    "Spawn",
    "Wall",
    "check_plan",
    "default_spawn",
    "deferred_validation",
    "ibc_occupant_limit",
    "plan_differences",
    "register_checker",
    "require_valid",
    "summary",
    "with_default_spawn",
]
