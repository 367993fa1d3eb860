"""Rooms of a foreign model (IfcSpace in IFC, space prims in USD), hiding places chosen among them, ids.

IFC and USD from other tools say nothing about hiding places, but they name their rooms. A user
picks hiding places by a room's name (``--hiding-space Schlafzimmer``: its LongName, Name,
GlobalId or prim path, exactly) or by what the room is used for (``--hiding-usage office``:
every room whose LongName, Name, ObjectType or category contains the word), or in the sidecar
(``{space: ...}``, ``{usage: ...}``, ``{area: ...}``). Each becomes the room's footprint clipped
to the floor inside the exterior wall, with the id ``hide-<room>``, unique.

Exits and doors of such models are named by :func:`opening_name`: what the model calls the door,
or the room it opens into, never a type name an architect cannot tell apart on a chart.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Sequence
from dataclasses import dataclass

from shapely.geometry import MultiPolygon, Polygon

from asi_design.core.errors import GeometryError, PlanError
from asi_design.core.registry import suggest
from asi_design.io._ifc_sidecar import Sidecar
from asi_design.plan.floorplan import FloorPlan, HidingPlace

__all__ = ["Space", "hiding_places", "opening_name", "shared_labels", "slug", "unique"]


@dataclass(frozen=True)
class Space:
    """A room: ``label`` is what people call it (``Bedroom 1``), ``number`` its number or prim name
    where that differs (``A202``), ``names`` what it answers to, ``usage`` the text that says what
    it is for, ``area`` its footprint at the cut (metres; an IFC room's pieces unioned, of which a
    hiding place takes the largest inside the floor)."""

    label: str
    names: tuple[str, ...]
    usage: str
    area: Polygon | MultiPolygon
    number: str = ""

    def ident(self, shared: set[str]) -> str:
        """``label``, with ``number`` where another room has the same label (``living-room-a102``)."""
        if self.label.casefold() in shared and self.number and self.number.casefold() != self.label.casefold():
            return f"{self.label}-{self.number}"
        return self.label


def shared_labels(spaces: Sequence[Space]) -> set[str]:
    """The (case-folded) labels more than one room carries."""
    seen: dict[str, int] = {}
    for s in spaces:
        seen[s.label.casefold()] = seen.get(s.label.casefold(), 0) + 1
    return {k for k, n in seen.items() if n > 1}


def slug(text: str, default: str = "id") -> str:
    """``text`` as an id: ASCII, lower case, words joined by ``-``, at most 48 characters."""
    ascii_text = unicodedata.normalize("NFKD", str(text)).encode("ascii", "ignore").decode()
    return re.sub(r"[^a-z0-9]+", "-", ascii_text.lower()).strip("-")[:48] or default


def unique(base: str, used: set[str]) -> str:
    """``base``, or ``base-2``, ``base-3``, ... whichever ``used`` does not hold yet (then it does)."""
    ident, n = base, 1
    while ident in used:
        n += 1
        ident = f"{base}-{n}"
    used.add(ident)
    return ident


_GUID = re.compile(r"^(?=.*\d)[0-9A-Fa-f]{8}(-?[0-9A-Fa-f]{2,12}){3,}$|^[0-9A-Za-z_$]{22}$")


def opening_name(name: str | None, tag: str | None = None, room: str | None = None) -> str:
    """An exit's or door's id before it is made unique, from what a foreign model calls it.

    Its Name, unless that is a type name (Revit's ``Family:Type:ElementId``); else its Tag (a door
    mark), unless that is a GUID or Revit's element id; else ``room``, the room it opens into
    (:meth:`Space.ident`); else Revit's ``family-elementid``; else ``door``.
    """
    name, tag = (name or "").strip(), (tag or "").strip()
    revit = name.count(":") >= 2  # "Family:Type:ElementId" names the type, not this door
    if name and not revit:
        return slug(name, "door")
    if tag and not _GUID.match(tag) and not (revit and tag == name.split(":")[-1]):
        return slug(tag, "door")
    if room and slug(room, ""):
        return slug(room)
    if revit:
        bits = name.split(":")
        return slug(f"{bits[0]}-{bits[-1]}", "door")
    return "door"


def _listing(spaces: Sequence[Space]) -> str:
    return (
        ", ".join(f"{s.label} ({s.number})" if s.number and s.number != s.label else s.label for s in spaces) or "none"
    )


def _by_name(spaces: Sequence[Space], name: str) -> Space | None:
    key = name.strip().casefold()
    return next((s for s in spaces if key in {n.casefold() for n in s.names}), None)


def _by_usage(spaces: Sequence[Space], word: str) -> list[Space]:
    key = word.strip().casefold()
    return [s for s in spaces if key and (key in s.usage.casefold() or key in s.label.casefold())]


def hiding_places(
    plan: FloorPlan,
    spaces: Sequence[Space],
    *,
    names: Sequence[str] = (),
    usages: Sequence[str] = (),
    sidecar: Sidecar | None = None,
    path,
    kind: str = "IfcSpace",
) -> list[HidingPlace]:
    """The hiding places asked for, in order: ``names``, then ``usages``, then the sidecar's entries.

    Raises:
        PlanError: a name or usage matches no room (with "did you mean" and the rooms there are),
            naming the sidecar and key path when the sidecar asked.
        GeometryError: a chosen room lies outside the floor.
    """
    wanted: list[tuple[Space | None, Polygon | None, int | None, bool, str | None]] = []
    names_known = [n for s in spaces for n in s.names]
    what = f"spaces: {_listing(spaces)}"

    def fail(msg: str, where: str | None = None) -> PlanError:
        if where is not None and sidecar is not None:
            return PlanError(msg, path=sidecar.path, where=where)
        return PlanError(msg, path=str(path))

    for name in names:
        s = _by_name(spaces, str(name))
        if s is None:
            raise fail(f"no {kind} {name!r} on this storey{suggest(str(name), names_known)}; {what}")
        wanted.append((s, None, None, False, None))
    for word in usages:
        found = _by_usage(spaces, str(word))
        if not found:
            raise fail(
                f"no {kind} used as {word!r} (in its LongName, Name, ObjectType or category) on this storey; {what}"
            )
        wanted += [(s, None, None, False, None) for s in found]
    for item in sidecar.hiding_places if sidecar is not None else ():
        if item.area is not None:
            wanted.append((None, Polygon(item.area), item.capacity, item.protected, item.id or "hide"))
        elif item.space is not None:
            s = _by_name(spaces, item.space)
            if s is None:
                raise fail(
                    f"no {kind} {item.space!r} on this storey{suggest(item.space, names_known)}; {what}",
                    f"{item.where}.space",
                )
            wanted.append((s, None, item.capacity, item.protected, item.id))
        else:
            found = _by_usage(spaces, item.usage or "")
            if not found:
                raise fail(f"no {kind} used as {item.usage!r} on this storey; {what}", f"{item.where}.usage")
            wanted += [(s, None, item.capacity, item.protected, item.id if len(found) == 1 else None) for s in found]

    out: list = []
    used: set[str] = set()
    taken: set[int] = set()
    shared = shared_labels(spaces)
    for space, area, cap, protected, ident in wanted:
        if space is not None:
            if id(space) in taken:  # asked for twice (by name and by usage): one hiding place
                continue
            taken.add(id(space))
            area, base = space.area, ident or f"hide-{space.ident(shared)}"
        else:  # a drawn area from the sidecar: both set when it was listed
            assert area is not None and ident is not None
            base = ident
        parts = [
            g
            for g in getattr(area.intersection(plan.inner_floor), "geoms", [area.intersection(plan.inner_floor)])
            if g.geom_type == "Polygon" and not g.is_empty
        ]
        if not parts:
            raise GeometryError(f"hiding place {base!r} lies outside the floor", path=str(path))
        hid = unique(slug(base, "hide"), used)
        out.append(HidingPlace(id=hid, area=max(parts, key=lambda p: p.area), capacity=cap, protected=protected))
    return out
