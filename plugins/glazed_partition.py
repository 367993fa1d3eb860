"""``glazed_partition``: a see-through partition.

Glass walls are common in offices; they stop people (shooter and occupants) but not sight.
Whether that is better than a solid wall is the kind of question this element lets a study
answer: occupants see the threat sooner, and so does the shooter.

    elements:
      - {kind: glazed_partition, path: [[10, 5], [10, 15], [18, 15]]}
"""

from __future__ import annotations

from asi_design.core.errors import PlanError
from asi_design.elements.types import ElementResult, ElementType, Param
from asi_design.plan.floorplan import FloorPlan, Obstacle

from ._geometry import band, clip_to_floor, require_inside

__all__ = ["GLAZED_PARTITION"]


def _build(plan: FloorPlan, p: dict) -> ElementResult:
    path = p["path"]
    for k, xy in enumerate(path):
        require_inside(plan, xy, f"path[{k}]")
    if any(a == b for a, b in zip(path, path[1:])):
        raise PlanError("has two equal consecutive points", where="path")
    area = clip_to_floor(plan, band(path, p["thickness"]))
    if area.is_empty:
        raise PlanError("the partition lies entirely in the exterior wall", where="path")
    return ElementResult(
        obstacles=(
            Obstacle(
                area=area, blocks_shooter=True, blocks_occupants=True, blocks_sight=False, kind="glazed_partition"
            ),
        ),
        notes=(f"glazed_partition: {len(path)} points, {area.area / p['thickness']:.1f} m long",),
    )


GLAZED_PARTITION = ElementType(
    kind="glazed_partition",
    description="glass partition along a polyline: blocks movement of shooter and occupants, not sight",
    doc=__doc__,
    build=_build,
    params=(
        Param(name="path", type="polyline", doc="centre line of the partition, two or more [x, y] points", unit="m"),
        Param(name="thickness", type="float", default=0.1, min=0.02, max=0.5, doc="thickness of the glazing", unit="m"),
    ),
    blocks_shooter=True,
    blocks_occupants=True,
    blocks_sight=False,
)
