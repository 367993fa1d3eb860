"""Elevators of an IFC model for the IFC reader: lift shafts as geometry, never a way out.

Fire codes assume nobody evacuates by lift (:class:`~asi_design.plan.building.Elevator`), so an
elevator is read for what it occupies: on each storey it serves, its footprint is a solid
obstacle of kind ``elevator``. Which elements are elevators, and where:

* **Elements**: every ``IfcTransportElement`` whose predefined type (IFC4 ``PredefinedType``,
  IFC2X3 ``OperationType``, or its type object's) is ``ELEVATOR``, or, where the type is not
  given (``NOTDEFINED``, ``USERDEFINED``, none), whose Name or ObjectType says lift, elevator or
  Aufzug. Escalators and moving walkways are other transport elements and are not read.
* **Storeys**: every storey read whose elevation its shape spans (:data:`REACH` m either way,
  as for stairs), and the one it is contained in.
* **Footprint**: the minimum rotated rectangle of its shape's vertices in the building's x-y
  (the car, or the shaft where the model draws one), kept where its centre lies on the storey.

Each one read or left out is written as a note.
"""

from __future__ import annotations

import re

from shapely.geometry import MultiPoint, Polygon

from asi_design.io import _ifc_model as mdl
from asi_design.io._ifc_stairs import REACH, StoreyFloor
from asi_design.io._spaces import opening_name, unique
from asi_design.plan.building import Elevator
from asi_design.plan.floorplan import Obstacle

__all__ = ["lift_elements", "read_elevators", "shafts_on"]

_NAMED = re.compile(r"\b(lift|elevator|aufzug)", re.I)
_UNTYPED = (None, "", "NOTDEFINED", "USERDEFINED")


def _kind(el) -> str | None:
    for attr in ("PredefinedType", "OperationType"):
        v = getattr(el, attr, None)
        if v not in _UNTYPED:
            return str(v).upper()
    typ = mdl.ifc_element.get_type(el)
    v = getattr(typ, "PredefinedType", None) if typ is not None else None
    return None if v in _UNTYPED else str(v).upper()


def lift_elements(model) -> list:
    """Every IfcTransportElement that is an elevator (by type, else by name), in file order."""
    out = []
    for el in model.by_type("IfcTransportElement"):
        kind = _kind(el)
        named = _NAMED.search(f"{el.Name or ''} {getattr(el, 'ObjectType', None) or ''}")
        if kind == "ELEVATOR" or (kind is None and named):
            out.append(el)
    return out


def _label(el) -> str:
    return f"IfcTransportElement {el.Name or el.GlobalId!r}"


def read_elevators(lifts, shp, floors: list[StoreyFloor], notes: list) -> list[Elevator]:
    """The :class:`Elevator` of each element of ``lifts`` (from :func:`lift_elements`) on ``floors``."""
    used: set[str] = set()
    out = []
    for el in lifts:
        s = shp.get(el.id())
        if s is None:
            notes.append(f"{_label(el)}: no geometry; left out")
            continue
        rect = MultiPoint([tuple(v) for v in s.mesh.vertices[:, :2]]).minimum_rotated_rectangle
        if not isinstance(rect, Polygon) or rect.area <= 0:
            notes.append(f"{_label(el)}: its shape has no plan area; left out")
            continue
        home = mdl.ifc_element.get_container(el)
        centre = rect.representative_point()
        served = [
            f
            for f in floors
            if (s.zmin - REACH <= f.elevation <= s.zmax + REACH or (home is not None and f.storey.entity == home))
            and f.walkable.convex_hull.contains(centre)
        ]
        if not served:
            notes.append(f"{_label(el)}: z {s.zmin:.2f} to {s.zmax:.2f} m serves no storey read; left out")
            continue
        base = opening_name(el.Name, el.Tag)
        ident = unique("elevator" if base == "door" else base, used)
        notes.append(
            f"elevator {ident!r} from {_label(el)}: serves {', '.join(f.id for f in served)}; footprint "
            f"{rect.area:.2f} m2, a solid shaft on each (geometry only: nobody evacuates by lift)"
        )
        out.append(Elevator(id=ident, storeys=tuple(f.id for f in served), footprint=rect))
    return out


def shafts_on(lifts, shp, floor: StoreyFloor, notes: list) -> list[Obstacle]:
    """The shafts of ``lifts`` on one storey read alone (``--storey``, or a model of one storey)."""
    return [e.shaft() for e in read_elevators(lifts, shp, [floor], notes)]
