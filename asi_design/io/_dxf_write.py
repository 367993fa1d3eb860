"""Writing a one-storey plan as a DXF drawing by the conventions the reader reads (``docs/formats.md``, "DXF").

What CAD users get when they ``asi-design convert plan.yaml plan.dxf``, and what the tests read
back: metres (``$INSUNITS`` 6); the outline and the exterior wall's inner face as closed
polylines on ``A-WALL-EXTR``; interior walls as polylines on ``A-WALL`` (a wall's own thickness
as the polyline's constant width); doors, exits and the entrance as INSERTs of a 1 m door block
scaled to their width, on ``A-DOOR``, ``A-DOOR-EXIT`` and ``A-DOOR-ENTR``, with an ``ID``
attribute; hiding places on ``A-AREA-HIDE`` with a ``<id> <capacity> [protected]`` label;
obstacles on ``A-COLS`` (furniture that blocks walking only on ``A-FURN``); the spawn on
``A-SPAWN``; the name and occupant count as custom properties ``ASI_NAME`` and ``ASI_OCCUPANTS``.

Design elements, buildings of several storeys, courtyards and obstacle flags other than those
two kinds have no DXF form here; such a plan is refused rather than written with parts missing.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import ezdxf
from shapely.geometry import MultiPolygon, Point

from asi_design.core.errors import PlanFormatError
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.geometry import local_direction

__all__ = ["DOOR_BLOCK", "write_dxf"]

DOOR_BLOCK = "ASI-DOOR"
"""A 1 m door: the opening along x from -0.5 to 0.5, a leaf and its swing; INSERTs scale it."""


def write_dxf(plan: FloorPlan, path: Path) -> None:
    """Write ``plan`` to ``path`` (metres); a plan the format cannot hold is a :class:`PlanFormatError`.

    The same plan writes the same bytes: ezdxf stamps the clock (at creation and at saving) and
    random GUIDs into a drawing unless told to write its fixed ones, and a file that differs from
    run to run defeats every comparison of outputs.
    """
    _refuse(plan, path)
    fixed = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        _write(plan, path)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = fixed


def _write(plan: FloorPlan, path: Path) -> None:
    doc = ezdxf.new("R2013", setup=False)
    doc.header["$INSUNITS"] = 6
    doc.header.custom_vars.append("ASI_NAME", plan.name)
    doc.header.custom_vars.append("ASI_OCCUPANTS", str(plan.occupant_count))
    for name in ("A-WALL-EXTR", "A-WALL", "A-DOOR", "A-DOOR-EXIT", "A-DOOR-ENTR", "A-AREA-HIDE", "A-FURN", "A-COLS"):
        doc.layers.add(name)
    doc.layers.add("A-SPAWN")
    block = doc.blocks.new(DOOR_BLOCK)
    block.add_line((-0.5, 0), (-0.5, 1.0))  # the leaf, open
    block.add_arc((-0.5, 0), 1.0, 0, 90)  # its swing
    block.add_attdef("ID", (0, 0), dxfattribs={"height": 0.1})
    msp = doc.modelspace()
    ring = list(plan.outline.exterior.coords)[:-1]
    msp.add_lwpolyline(ring, close=True, dxfattribs={"layer": "A-WALL-EXTR"})
    inner = plan.inner_floor
    for part in inner.geoms if isinstance(inner, MultiPolygon) else [inner]:
        msp.add_lwpolyline(list(part.exterior.coords)[:-1], close=True, dxfattribs={"layer": "A-WALL-EXTR"})
    for w in plan.walls:
        pts = list(w.path) if w.path is not None else list(w.guide().coords)
        attribs: dict[str, Any] = {"layer": "A-WALL"}
        if w.thickness is not None:
            attribs["const_width"] = w.thickness
        closed = len(pts) > 2 and pts[0] == pts[-1]
        msp.add_lwpolyline(pts[:-1] if closed else pts, close=closed, dxfattribs=attribs)
    guide = plan.outline.exterior
    walls = plan._door_guide if plan._door_guide is not None else guide
    for d in plan.doors:
        _door(msp, walls, d.at, d.width, d.id, "A-DOOR")
    for e in plan.exits:
        _door(msp, guide, e.at, e.width, e.id, "A-DOOR-ENTR" if e.is_entrance else "A-DOOR-EXIT")
    for h in plan.hiding_places:
        msp.add_lwpolyline(list(h.area.exterior.coords)[:-1], close=True, dxfattribs={"layer": "A-AREA-HIDE"})
        label = " ".join([h.id] + ([str(h.capacity)] if h.capacity is not None else []))
        label += " protected" if h.protected else ""
        p = h.area.representative_point()
        msp.add_text(label, dxfattribs={"layer": "A-AREA-HIDE", "height": 0.3, "insert": (p.x, p.y)})
    for o in plan.obstacles:
        layer = "A-COLS" if o.blocks_sight else "A-FURN"
        for part in o.area.geoms if isinstance(o.area, MultiPolygon) else [o.area]:
            msp.add_lwpolyline(list(part.exterior.coords)[:-1], close=True, dxfattribs={"layer": layer})
    if plan.shooter_spawn is not None:
        msp.add_lwpolyline(
            list(plan.shooter_spawn.polygon.exterior.coords)[:-1], close=True, dxfattribs={"layer": "A-SPAWN"}
        )
    doc.saveas(str(path))


def _door(msp, guide, at, width: float, did: str | None, layer: str) -> None:
    ux, uy = local_direction(guide, Point(at))
    ref = msp.add_blockref(
        DOOR_BLOCK,
        at,
        dxfattribs={"layer": layer, "xscale": width, "yscale": width, "rotation": math.degrees(math.atan2(uy, ux))},
    )
    if did is not None:
        ref.add_attrib("ID", did, at, dxfattribs={"height": 0.1, "layer": layer})


def _refuse(plan: FloorPlan, path: Path) -> None:
    why = None
    if plan.levels:
        why = "a building of several storeys (write one storey, or use YAML or USD)"
    elif plan.elements:
        why = "design elements (DXF has no form for them; use YAML or USD)"
    elif plan.outline.interiors:
        why = "courtyards (holes in the outline)"
    elif any(
        not (o.blocks_shooter and o.blocks_occupants) or o.active_after or o.kind != "obstacle" for o in plan.obstacles
    ):
        why = "obstacles that block only some of movement, the shooter and sight, or change in time"
    if why:
        raise PlanFormatError(f"cannot write {why} as DXF", path=str(path))
