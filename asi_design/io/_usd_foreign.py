"""USD stages from other tools: readable ids, their rooms, and what the user fills in for them.

A stage exported from a BIM tool carries ``ifc:class`` (or ``class`` labels) and the element's
IFC attributes (``ifc:Name``, ``ifc:Tag``, ``ifc:LongName``, ``ifc:ObjectType``), often on an
Xform whose mesh children have names like ``Panel`` or ``Body``. So ids come from, in order:
``asi:id``; ``ifc:Name``/``ifc:Tag`` (and for exits and doors the room they open into, by the
rules of :func:`~asi_design.io._spaces.opening_name`); the prim's name unless it is such a
generic mesh name, else the nearest ancestor's name that is not. ``IfcSpace`` prims (and
``space``/``room`` class labels) are rooms: ``--hiding-space``, ``--hiding-usage`` and the sidecar
pick hiding places among them, as for IFC. Whatever else the stage lacks falls back with a
warning showing the value used: the shooter spawn, the occupant count.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from pxr import Usd

from asi_design.core.diagnostics import Issue
from asi_design.core.errors import PlanError
from asi_design.core.registry import suggest
from asi_design.io._ifc_sidecar import Sidecar
from asi_design.io._spaces import Space, hiding_places, opening_name, slug
from asi_design.plan.floorplan import EXIT, MAIN_ENTRANCE, Exit, FloorPlan, Spawn

__all__ = ["GENERIC_NAME", "apply_options", "feature_id", "foreign_text", "readable_name", "space_of"]

GENERIC_NAME = re.compile(
    r"^(panel|mesh|geom|geometry|body|shape|solid|part|object|node|instance|prototype|cube|box|surface|brep|"
    r"polygon|polymesh|element|gprim|model|representation|item)[_\-. ]?\d*$",
    re.I,
)
_TIME = Usd.TimeCode.EarliestTime()
_SIDECAR_IFC_ONLY = ("storey", "exits")


def foreign_text(prim: Usd.Prim, key: str) -> str | None:
    """The string value of the ``ifc:`` attribute named ``key`` (any case) on ``prim``, else None."""
    best = None
    for attr in prim.GetAttributes():
        parts = attr.GetName().split(":")
        if len(parts) >= 2 and parts[0].lower() == "ifc" and parts[-1].lower() == key.lower():
            value = attr.Get(_TIME)
            if isinstance(value, str) and value.strip() and (best is None or len(parts) < best[0]):
                best = (len(parts), value.strip())
    return None if best is None else best[1]


def _near(prim: Usd.Prim, key: str, root: Usd.Prim | None) -> str | None:
    """``foreign_text`` on the prim, else its parent (an Xform carrying the element's attributes)."""
    value = foreign_text(prim, key)
    parent = prim.GetParent()
    if value is None and parent and parent.IsValid() and not parent.IsPseudoRoot() and parent != root:
        value = foreign_text(parent, key)
    return value


def readable_name(prim: Usd.Prim, root: Usd.Prim | None) -> str:
    """The prim's name, or the nearest ancestor's where it is a generic mesh name (``Panel``)."""
    p = prim
    while GENERIC_NAME.match(p.GetName()):
        parent = p.GetParent()
        if not parent or not parent.IsValid() or parent.IsPseudoRoot() or parent == root:
            break
        p = parent
    return p.GetName()


def feature_id(prim: Usd.Prim, root: Usd.Prim | None, *, opening: bool = False, room: str | None = None) -> str:
    """The id of a feature with no ``asi:id`` (see the module docstring)."""
    name, tag = _near(prim, "Name", root), _near(prim, "Tag", root)
    if opening and (name or tag):
        return opening_name(name, tag, room)
    if name:
        return slug(name)
    readable = readable_name(prim, root)
    if opening and room and GENERIC_NAME.match(readable):
        return slug(room)
    return readable


def space_of(prim: Usd.Prim, root: Usd.Prim | None, area) -> Space:
    """A room prim as a :class:`Space`: its LongName (else Name, else prim name), and its usage words."""
    long_name, name = _near(prim, "LongName", root), _near(prim, "Name", root)
    readable = readable_name(prim, root)
    label = long_name or name or readable
    words = [long_name, name, _near(prim, "ObjectType", root), _near(prim, "Category", root)]
    usage = " ".join(w for w in words if w) or label
    names = tuple(
        dict.fromkeys(n for n in (label, name, readable, str(prim.GetPath()), _near(prim, "GlobalId", root)) if n)
    )
    number = name if long_name and name and name != long_name else ""
    return Space(label=label, names=names, usage=usage, area=area, number=number)


def _entrance(plan: FloorPlan, wanted: str, path: str, where_file: str | None) -> FloorPlan:
    key = wanted.strip().casefold()
    pick = next(
        (i for i, e in enumerate(plan.exits) if key in {e.id.casefold(), str(e.meta.get("name", "")).casefold()}), None
    )
    if pick is None:
        raise PlanError(
            f"no exit {wanted!r} for the entrance{suggest(wanted, [e.id for e in plan.exits])}",
            path=where_file or path,
            where="entrance" if where_file else None,
        )
    exits = tuple(
        Exit(id=e.id, at=e.at, width=e.width, role=MAIN_ENTRANCE if i == pick else EXIT, meta=e.meta)
        for i, e in enumerate(plan.exits)
    )
    return plan.replace(exits=exits, provenance=plan.provenance + (f"entrance {exits[pick].id!r}: given",))


def apply_options(
    plan: FloorPlan,
    spaces: Sequence[Space],
    *,
    path: str,
    entrance: str | None = None,
    hiding_spaces: Sequence[str] = (),
    hiding_usage: Sequence[str] = (),
    sidecar: Sidecar | None = None,
) -> FloorPlan:
    """``plan`` with what the user said about it: entrance, hiding rooms, sidecar (options win over it)."""
    if sidecar is not None:
        for key in _SIDECAR_IFC_ONLY:
            if getattr(sidecar, key, None):
                raise PlanError(
                    f"{key} is for IFC models; a USD stage is one storey with its own exits",
                    path=sidecar.path,
                    where=key,
                )
    notes = list(plan.provenance)
    wanted = entrance or (sidecar.entrance if sidecar is not None else None)
    if wanted:
        plan = _entrance(plan, wanted, path, None if entrance or sidecar is None else sidecar.path)
        notes = list(plan.provenance)
    chosen = hiding_places(
        plan, spaces, names=tuple(hiding_spaces), usages=tuple(hiding_usage), sidecar=sidecar, path=path, kind="space"
    )
    if sidecar is not None and sidecar.occupants:
        notes = [n for n in notes if not (isinstance(n, Issue) and n.code == "F120")] + [
            f"{sidecar.occupants} occupants (sidecar)"
        ]
        plan = plan.replace(occupant_count=sidecar.occupants)
    if sidecar is not None and sidecar.spawn is not None:
        plan = plan.replace(shooter_spawn=Spawn(center=sidecar.spawn[0], size=sidecar.spawn[1]))
    return plan.replace(hiding_places=plan.hiding_places + tuple(chosen), provenance=tuple(notes))
