"""Tiny IFC models for the importer tests, built with ``ifcopenshell.api`` (no data files needed).

The public sample models (FZK-Haus, duplex, IfcOpenHouse) live outside the repository, so every
rule the importer applies to them is also exercised on models written here, each a few walls in
a temporary folder. :class:`ModelBuilder` writes one element at a time; the ``*_model``
functions below are the buildings the tests share, each shaped after the sample it stands in for:

* :func:`box_model`: a 10 x 8 m box with no property sets and no space boundaries (walls are
  exterior by geometry), a Lobby, and an empty upper storey.
* :func:`duplex_model`: four storeys (-1.25, 0, 3.1, 6 m) like the Revit duplex, walls and doors
  flagged with ``IsExternal``, a party wall, Revit door names, a Foyer, strays above the cut.
* :func:`fzk_model`: no property sets at all; walls are exterior by their EXTERNAL
  ``IfcRelSpaceBoundary`` and the front door opens into the Flur by a space boundary, like
  ArchiCAD's FZK-Haus; its upper storey has only two walls.
* :func:`openhouse_model`: millimetre units, one unnamed storey without Elevation, a door with no
  name or pset that sits in its wall through IfcRelVoidsElement/IfcRelFillsElement.
* :func:`stair_model`: two storeys joined by an IfcStair in an enclosure with an exit to the
  outside at grade, a balcony door upstairs: what the whole-building reading is tested on.

Coordinates and sizes are always given in metres; the builder converts them to the file's unit.
A wall runs from ``start`` to ``end`` with its thickness on the left, so a box drawn
anticlockwise has its walls inside the outline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import ifcopenshell
import ifcopenshell.api.aggregate
import ifcopenshell.api.context
import ifcopenshell.api.feature
import ifcopenshell.api.geometry
import ifcopenshell.api.project
import ifcopenshell.api.pset
import ifcopenshell.api.root
import ifcopenshell.api.spatial
import ifcopenshell.api.type
import ifcopenshell.api.unit
import ifcopenshell.guid
import numpy as np

__all__ = [
    "DUPLEX_FRONT",
    "SHAFTS",
    "STAIR_FLIGHT",
    "ModelBuilder",
    "box_model",
    "duplex_model",
    "fzk_model",
    "office_model",
    "openhouse_model",
    "stair_model",
]


@dataclass(frozen=True)
class _Run:
    """Where a wall lies, kept so doors can be placed along it."""

    x: float
    y: float
    angle: float  # degrees
    length: float
    thickness: float
    z: float


class ModelBuilder:
    """One IFC4 model under construction: storeys, walls, doors, spaces, boundaries, in metres.

    Args:
        unit: ``"METRE"`` or ``"MILLIMETRE"``: the file's length unit (coordinates are still
            given in metres here; the raw attributes the builder writes are scaled).
        name: the IfcProject's name.
    """

    def __init__(self, *, unit: str = "METRE", name: str = "Test") -> None:
        api = ifcopenshell.api
        self.f = api.project.create_file(version="IFC4")
        self.project = api.root.create_entity(self.f, ifc_class="IfcProject", name=name)
        prefix = {"METRE": None, "MILLIMETRE": "MILLI"}[unit]
        api.unit.assign_unit(self.f, units=[api.unit.add_si_unit(self.f, unit_type="LENGTHUNIT", prefix=prefix)])
        self.k = 1000.0 if prefix else 1.0  # file units per metre, for raw attributes
        model = api.context.add_context(self.f, context_type="Model")
        self.body = api.context.add_context(
            self.f, context_type="Model", context_identifier="Body", target_view="MODEL_VIEW", parent=model
        )
        site = api.root.create_entity(self.f, ifc_class="IfcSite", name="Site")
        self.building = api.root.create_entity(self.f, ifc_class="IfcBuilding", name="Building")
        api.aggregate.assign_object(self.f, products=[site], relating_object=self.project)
        api.aggregate.assign_object(self.f, products=[self.building], relating_object=site)
        self._runs: dict[int, _Run] = {}
        self._z: dict[int, float] = {}

    # ------------------------------------------------------------------ spatial structure
    def storey(self, name: str | None, elevation: float | None = 0.0, *, placement_z: float | None = None):
        """An IfcBuildingStorey; ``elevation`` in metres or ``None`` for none.

        The storey is placed at ``placement_z`` (default: its elevation, or 0); its elements are
        put at that height, so they cross the importer's cut at floor + 1.2 m.
        """
        api = ifcopenshell.api
        st = api.root.create_entity(self.f, ifc_class="IfcBuildingStorey", name=name)
        if elevation is not None:
            st.Elevation = elevation * self.k
        api.aggregate.assign_object(self.f, products=[st], relating_object=self.building)
        z = placement_z if placement_z is not None else (elevation or 0.0)
        api.geometry.edit_object_placement(self.f, product=st, matrix=_matrix(0.0, 0.0, z, 0.0))
        self._z[st.id()] = z
        return st

    def _element(self, cls, storey, name, x, y, angle, length, thickness, height, *, z=None, **attrs):
        """An extruded box of ``cls``: ``length`` along ``angle`` from (x, y), ``thickness`` to its left."""
        api = ifcopenshell.api
        el = api.root.create_entity(self.f, ifc_class=cls, name=name)
        for key, value in attrs.items():
            setattr(el, key, value)
        if cls == "IfcSpace":
            api.aggregate.assign_object(self.f, products=[el], relating_object=storey)
        else:
            api.spatial.assign_container(self.f, products=[el], relating_structure=storey)
        rep = api.geometry.add_wall_representation(
            self.f, context=self.body, length=length, height=height, thickness=thickness
        )
        api.geometry.assign_representation(self.f, product=el, representation=rep)
        z0 = self._z[storey.id()] if z is None else z
        api.geometry.edit_object_placement(self.f, product=el, matrix=_matrix(x, y, z0, angle))
        return el, z0

    def _pset(self, el, pset: str, props: dict) -> None:
        props = {k: v for k, v in props.items() if v is not None}
        if props:
            p = ifcopenshell.api.pset.add_pset(self.f, product=el, name=pset)
            ifcopenshell.api.pset.edit_pset(self.f, pset=p, properties=props)

    # ------------------------------------------------------------------ building elements
    def wall(
        self,
        storey,
        start,
        end,
        *,
        name: str | None = None,
        thickness: float = 0.25,
        height: float = 3.0,
        external: bool | None = None,
        wall_type=None,
        z: float | None = None,
    ):
        """A straight IfcWall from ``start`` to ``end`` (metres), thickness on its left.

        Args:
            external: ``Pset_WallCommon.IsExternal``; ``None`` writes no property set.
            wall_type: an IfcWallType from :meth:`wall_type` (its psets are inherited).
            z: base height in metres (default: the storey's), to file a wall at the wrong height.
        """
        (x0, y0), (x1, y1) = start, end
        angle = math.degrees(math.atan2(y1 - y0, x1 - x0))
        length = math.hypot(x1 - x0, y1 - y0)
        el, z0 = self._element("IfcWall", storey, name, x0, y0, angle, length, thickness, height, z=z)
        self._pset(el, "Pset_WallCommon", {"IsExternal": external})
        if wall_type is not None:
            ifcopenshell.api.type.assign_type(self.f, related_objects=[el], relating_type=wall_type)
        self._runs[el.id()] = _Run(x0, y0, angle, length, thickness, z0)
        return el

    def wall_type(self, name: str, *, external: bool):
        """An IfcWallType carrying ``Pset_WallCommon.IsExternal``."""
        t = ifcopenshell.api.root.create_entity(self.f, ifc_class="IfcWallType", name=name)
        self._pset(t, "Pset_WallCommon", {"IsExternal": external})
        return t

    def box_walls(
        self, storey, x0, y0, x1, y1, *, names=("S", "E", "N", "W"), thickness=0.25, external=None, wall_type=None
    ) -> list:
        """Four walls drawn anticlockwise round the rectangle, inside it: outline (x0, y0)-(x1, y1)."""
        corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        return [
            self.wall(
                storey,
                corners[i],
                corners[(i + 1) % 4],
                name=names[i],
                thickness=thickness,
                external=external,
                wall_type=wall_type,
            )
            for i in range(4)
        ]

    def door(
        self,
        storey,
        *,
        wall=None,
        offset: float = 0.0,
        inset: float = 0.0,
        at=None,
        angle: float = 0.0,
        width: float = 1.0,
        depth: float | None = None,
        height: float = 2.1,
        name: str | None = None,
        tag: str | None = None,
        external: bool | None = None,
        fire_exit: bool | None = None,
        overall_width: bool = True,
        fill: bool = False,
        z: float | None = None,
    ):
        """An IfcDoor box, ``width`` long, in ``wall`` from ``offset`` metres along it, or at ``at``.

        Args:
            inset: how far the door stands from the wall's outer face into the building (a
                recessed door), metres.
            at, angle: the door's start corner and direction, for a door not in a wall.
            external, fire_exit: ``Pset_DoorCommon.IsExternal`` / ``FireExit`` (``None``: unset).
            overall_width: write ``OverallWidth`` (else the importer measures the box).
            fill: put the door in ``wall`` through an IfcOpeningElement (IfcRelVoidsElement +
                IfcRelFillsElement), as IfcOpenHouse does.
        """
        if wall is not None:
            run = self._runs[wall.id()]
            c, s = math.cos(math.radians(run.angle)), math.sin(math.radians(run.angle))
            x, y, angle = run.x + c * offset - s * inset, run.y + s * offset + c * inset, run.angle
            depth = run.thickness if depth is None else depth
        else:
            x, y = at
            depth = 0.25 if depth is None else depth
        attrs = {"OverallHeight": height * self.k, "Tag": tag}
        if overall_width:
            attrs["OverallWidth"] = width * self.k
        el, z0 = self._element("IfcDoor", storey, name, x, y, angle, width, depth, height, z=z, **attrs)
        self._pset(el, "Pset_DoorCommon", {"IsExternal": external, "FireExit": fire_exit})
        if fill:
            api = ifcopenshell.api
            opening = api.root.create_entity(self.f, ifc_class="IfcOpeningElement", name=f"{name or 'door'} opening")
            api.geometry.edit_object_placement(self.f, product=opening, matrix=_matrix(x, y, z0, angle))
            api.feature.add_feature(self.f, feature=opening, element=wall)
            api.feature.add_filling(self.f, opening=opening, element=el)
        return el

    def space(self, storey, name: str, rect, *, long_name: str | None = None, height: float = 2.5):
        """An IfcSpace over ``rect = (x0, y0, x1, y1)`` metres, Name + optional LongName."""
        x0, y0, x1, y1 = rect
        el, _ = self._element("IfcSpace", storey, name, x0, y0, 0.0, x1 - x0, y1 - y0, height, LongName=long_name)
        return el

    def boundary(self, space, element, kind: str = "INTERNAL"):
        """An IfcRelSpaceBoundary (no connection geometry) between ``space`` and ``element``."""
        return self.f.create_entity(
            "IfcRelSpaceBoundary",
            GlobalId=ifcopenshell.guid.new(),
            RelatingSpace=space,
            RelatedBuildingElement=element,
            PhysicalOrVirtualBoundary="PHYSICAL",
            InternalOrExternalBoundary=kind,
        )

    def stair(
        self,
        storey,
        *,
        at,
        angle: float = 0.0,
        length: float,
        width: float,
        rise: float,
        name: str | None = None,
        ramp: bool = False,
        psets: dict[str, dict] | None = None,
    ):
        """An IfcStair (or IfcRamp) contained in ``storey`` with one flight aggregated into it.

        The flight is a box ``length`` long along ``angle`` from ``at``, ``width`` to its left and
        ``rise`` high from the storey's floor (a block where a real flight is a wedge: the reader
        only projects it and measures its height). ``psets`` go on the flight, lengths in metres
        (scaled to the file's unit here when their name says a length).
        """
        api = ifcopenshell.api
        whole = api.root.create_entity(self.f, ifc_class="IfcRamp" if ramp else "IfcStair", name=name)
        api.spatial.assign_container(self.f, products=[whole], relating_structure=storey)
        z0 = self._z[storey.id()]
        api.geometry.edit_object_placement(self.f, product=whole, matrix=_matrix(at[0], at[1], z0, angle))
        flight = api.root.create_entity(
            self.f, ifc_class="IfcRampFlight" if ramp else "IfcStairFlight", name=f"{name or 'stair'} flight"
        )
        api.aggregate.assign_object(self.f, products=[flight], relating_object=whole)
        rep = api.geometry.add_wall_representation(
            self.f, context=self.body, length=length, height=rise, thickness=width
        )
        api.geometry.assign_representation(self.f, product=flight, representation=rep)
        api.geometry.edit_object_placement(self.f, product=flight, matrix=_matrix(at[0], at[1], z0, angle))
        lengths = ("RiserHeight", "TreadLength", "ClearWidth", "Width")
        for pset, props in (psets or {}).items():
            self._pset(flight, pset, {k: v * self.k if k in lengths else v for k, v in props.items()})
        return whole, flight

    def lift(self, storey, *, at, size, height: float, name: str | None = None, kind: str = "ELEVATOR"):
        """An IfcTransportElement of ``PredefinedType`` ``kind`` contained in ``storey``: a box
        ``size = (dx, dy)`` from ``at``, ``height`` high from the storey's floor (a lift car or shaft)."""
        api = ifcopenshell.api
        el = api.root.create_entity(self.f, ifc_class="IfcTransportElement", name=name, predefined_type=kind)
        api.spatial.assign_container(self.f, products=[el], relating_structure=storey)
        rep = api.geometry.add_wall_representation(
            self.f, context=self.body, length=size[0], height=height, thickness=size[1]
        )
        api.geometry.assign_representation(self.f, product=el, representation=rep)
        api.geometry.edit_object_placement(self.f, product=el, matrix=_matrix(at[0], at[1], self._z[storey.id()], 0.0))
        return el

    def write(self, path: Path) -> Path:
        self.f.write(str(path))
        return Path(path)


def _matrix(x: float, y: float, z: float, angle: float) -> np.ndarray:
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, z], [0, 0, 0, 1.0]])


# ---------------------------------------------------------------------- the shared buildings
def box_model(
    path: Path,
    *,
    doors=((4.0, 0.0, 0.0, 1.0),),
    space: str | None = "Lobby",
    empty_storey: bool = True,
    unit: str = "METRE",
) -> Path:
    """A 10 x 8 m box of 0.25 m walls (no psets, no space boundaries), an interior 0.1 m wall at
    x = 5.9..6, doors as ``(x, y, angle, width)`` boxes named D1, D2, ..., and an IfcSpace of
    4 x 3 m in the south-west corner (0.25..4.25 x 0.25..3.25) on storey Ground (0 m); with
    ``empty_storey`` a storey "Empty" at 3 m with nothing on it."""
    b = ModelBuilder(unit=unit)
    ground = b.storey("Ground", 0.0)
    if empty_storey:
        b.storey("Empty", 3.0)
    b.box_walls(ground, 0, 0, 10, 8)
    b.wall(ground, (6, 0.25), (6, 7.75), name="Inner", thickness=0.1)
    for i, (x, y, angle, width) in enumerate(doors):
        b.door(ground, at=(x, y), angle=angle, width=width, name=f"D{i + 1}")
    if space:
        b.space(ground, space, (0.25, 0.25, 4.25, 3.25))
    return b.write(path)


DUPLEX_FRONT = "M_Single-Flush:1250 x 2134mm:146596"  # Revit's Family:Type:ElementId


def duplex_model(path: Path) -> Path:
    """Four storeys like the Revit duplex: T/FDN -1.25 m, Level 1 0 m, Level 2 3.1 m, Roof 6 m.

    Level 1 is an 8 x 12 m box of 0.3 m walls flagged ``IsExternal = TRUE`` (Ext-S/E/N/W), split by
    a 0.2 m party wall at y = 6 also flagged external (it is off the outer ring, so it must stay
    an interior wall), and two 0.1 m partitions flagged ``FALSE``. Doors, all with
    ``Pset_DoorCommon``:

    * ``M_Single-Flush:1250 x 2134mm:146596``: 1.25 m front door of unit A, east wall, into space
      A101 "Foyer"; external.
    * ``Back A``: 0.81 m, south wall, external, FireExit; ``Front B``: 1.4 m, west wall of unit
      B, external, into space B101 "Living".
    * ``Inner A``, ``Inner B``: 0.8 m, one in each partition, ``IsExternal = FALSE``.
    * ``Stray``: a wall and a door filed under Level 1 but standing at Level 2's height.

    Level 2 has the same box and one interior door, no exterior door; T/FDN has walls only (no
    doors); Roof has nothing.
    """
    b = ModelBuilder(name="Duplex")
    b.storey("Roof", 6.0)  # written out of order: the importer must sort them
    l1 = b.storey("Level 1", 0.0)
    l2 = b.storey("Level 2", 3.1)
    fdn = b.storey("T/FDN", -1.25)
    b.box_walls(fdn, 0, 0, 8, 12, names=("Fdn-S", "Fdn-E", "Fdn-N", "Fdn-W"), thickness=0.3)

    s, e, _, w = b.box_walls(l1, 0, 0, 8, 12, names=("Ext-S", "Ext-E", "Ext-N", "Ext-W"), thickness=0.3, external=True)
    b.wall(l1, (0.3, 5.9), (7.7, 5.9), name="Party", thickness=0.2, external=True)
    part_a = b.wall(l1, (3.0, 0.3), (3.0, 5.9), name="Part-A", thickness=0.1, external=False)
    part_b = b.wall(l1, (5.0, 6.1), (5.0, 11.7), name="Part-B", thickness=0.1, external=False)
    b.wall(l1, (1.0, 1.0), (2.0, 1.0), name="Stray wall", thickness=0.1, external=False, z=3.1)
    b.door(l1, wall=e, offset=2.0, width=1.25, name=DUPLEX_FRONT, external=True)
    b.door(l1, wall=s, offset=5.0, width=0.81, name="Back A", external=True, fire_exit=True)
    b.door(l1, wall=w, offset=2.0, width=1.4, name="Front B", external=True)  # W runs south: y = 10 .. 8.6
    b.door(l1, wall=part_a, offset=2.0, width=0.8, name="Inner A", external=False)
    b.door(l1, wall=part_b, offset=3.0, width=0.8, name="Inner B", external=False)
    b.door(l1, at=(6.0, 3.0), width=0.9, name="Stray", external=False, z=3.1)
    b.space(l1, "A101", (3.05, 0.3, 7.7, 5.8), long_name="Foyer")
    b.space(l1, "B101", (0.3, 6.1, 7.7, 11.7), long_name="Living")

    b.box_walls(l2, 0, 0, 8, 12, names=("L2-S", "L2-E", "L2-N", "L2-W"), thickness=0.3, external=True)
    inner = b.wall(l2, (3.0, 0.3), (3.0, 11.7), name="L2-Part", thickness=0.1, external=False)
    b.door(l2, wall=inner, offset=3.0, width=0.8, name="Bedroom", external=False)
    return b.write(path)


def fzk_model(path: Path) -> Path:
    """ArchiCAD-style: no property sets; EXTERNAL space boundaries say which walls are exterior.

    Erdgeschoss (0 m): a 12 x 10 m box of 0.3 m walls Wand-Ext-ERDG-1..4 (S, E, N, W), each with
    an EXTERNAL boundary; interior 0.1 m walls Wand-Int-ERDG-1 (x = 3.9..4, y = 0.3..9.7) and -2
    (y = 6.5..6.6, x = 4..11.7) with INTERNAL ones. Spaces (Name, LongName): 1 "Flur"
    4.1..11.7 x 5.5..6.5 (a 7.6 m2 hall), 2 "Wohnen" 4.1..11.7 x 0.3..5.5, 3 "Kueche"
    0.3..3.9 x 0.3..9.7, 4 "Schlafzimmer" 4.1..11.7 x 6.6..9.7. Doors, no psets: Haustuer
    1.01 m (no OverallWidth) in the east wall at y = 5.5..6.51, opening into Flur by a space
    boundary; Terrassentuer 2.01 m in the south wall at x = 6..8.01, into Wohnen; Innentuer 0.8 m
    in Wand-Int-ERDG-1 (y = 4.3..5.1), Schlafzimmertuer 0.8 m in Wand-Int-ERDG-2 (x = 7.0..7.8).

    Dachgeschoss (2.7 m): two gable walls only, each with an EXTERNAL boundary of space 5 "Dach",
    and no doors.
    """
    b = ModelBuilder(name="FZK")
    eg = b.storey("Erdgeschoss", 0.0)
    dg = b.storey("Dachgeschoss", 2.7)
    ext = b.box_walls(eg, 0, 0, 12, 10, names=tuple(f"Wand-Ext-ERDG-{i}" for i in range(1, 5)), thickness=0.3)
    int1 = b.wall(eg, (4.0, 0.3), (4.0, 9.7), name="Wand-Int-ERDG-1", thickness=0.1)
    int2 = b.wall(eg, (4.0, 6.5), (11.7, 6.5), name="Wand-Int-ERDG-2", thickness=0.1)
    flur = b.space(eg, "1", (4.1, 5.5, 11.7, 6.5), long_name="Flur")
    wohnen = b.space(eg, "2", (4.1, 0.3, 11.7, 5.5), long_name="Wohnen")
    kueche = b.space(eg, "3", (0.3, 0.3, 3.9, 9.7), long_name="Kueche")
    schlaf = b.space(eg, "4", (4.1, 6.6, 11.7, 9.7), long_name="Schlafzimmer")
    front = b.door(eg, wall=ext[1], offset=5.5, width=1.01, name="Haustuer", overall_width=False)
    terrace = b.door(eg, wall=ext[0], offset=6.0, width=2.01, name="Terrassentuer")
    inner = b.door(eg, wall=int1, offset=4.0, width=0.8, name="Innentuer")
    bedroom = b.door(eg, wall=int2, offset=3.0, width=0.8, name="Schlafzimmertuer")
    for sp, walls in (
        (flur, [ext[1]]),
        (wohnen, [ext[0], ext[1]]),
        (kueche, [ext[0], ext[2], ext[3]]),
        (schlaf, [ext[1], ext[2]]),
    ):
        for wl in walls:
            b.boundary(sp, wl, "EXTERNAL")
    for sp, walls in ((flur, [int2]), (wohnen, [int1]), (kueche, [int1]), (schlaf, [int2])):
        for wl in walls:
            b.boundary(sp, wl, "INTERNAL")
    b.boundary(flur, front, "EXTERNAL")
    b.boundary(wohnen, terrace, "EXTERNAL")
    b.boundary(wohnen, inner, "INTERNAL")
    b.boundary(schlaf, bedroom, "INTERNAL")
    dach = b.space(dg, "5", (0.3, 0.3, 11.7, 9.7), long_name="Dach")
    for gable in (
        b.wall(dg, (0, 10), (0, 0), name="Giebel-W", thickness=0.3),
        b.wall(dg, (12, 0), (12, 10), name="Giebel-E", thickness=0.3),
    ):
        b.boundary(dach, gable, "EXTERNAL")
    return b.write(path)


def openhouse_model(path: Path, *, placement_z: float = 0.0) -> Path:
    """IfcOpenHouse-style: millimetre units, one storey with no Name and no Elevation, no psets,
    no spaces. A 10 x 5.36 m box from (-5, -0.18) of 0.36 m walls; one door with no name, 1.0 m
    wide, in the east wall from y = 2.0, filling an opening in it. With ``placement_z`` the
    storey and everything on it stand that many metres up."""
    b = ModelBuilder(unit="MILLIMETRE", name="IfcOpenHouse")
    st = b.storey(None, None, placement_z=placement_z)
    _, east, _, _ = b.box_walls(st, -5, -0.18, 5, 5.18, names=(None, None, None, None), thickness=0.36)
    b.door(st, wall=east, offset=2.18, width=1.0, fill=True)
    return b.write(path)


STAIR_FLIGHT = (14.5, 1.5, 90.0, 5.6, 1.3)
"""The stair building's flight: (x, y, angle, length, width): x 13.2..14.5, y 1.5..7.1 m."""


def stair_model(path: Path, *, flight=STAIR_FLIGHT, psets=None, extra_storeys: bool = False, lifts: tuple = ()) -> Path:
    """Two storeys joined by a stair in an enclosure, like a small office's egress stair.

    Storeys Ground (0 m) and First (3.5 m), each a 16 x 10 m box of 0.3 m walls flagged
    ``IsExternal`` (S, E, N, W; First's G1-...), with a 0.2 m interior wall at x = 10.8..11
    (``IsExternal = FALSE``) closing off the stair enclosure x = 11..15.7 and an inner door in it
    on each storey (``Stair Door G``, ``Stair Door 1``, 1.0 m, y = 4.3..5.3). Ground: ``Main
    Entrance`` (1.8 m, west wall, y = 4.2..6) into the space "Lobby" and ``Stair Exit`` (1.0 m,
    east wall, y = 2..3) from the enclosure to the outside at grade. First: a ``Balcony`` door
    (0.9 m, external, north wall, x = 12.1..13) and a space "Office" west of the enclosure.

    The stair (``Egress Stair``, an IfcStair contained in Ground with one IfcStairFlight) is a
    block ``flight = (x, y, angle, length, width)`` rising 3.3 m, stopping 0.2 m under First as
    exporters do; ``psets`` go on the flight (default: ``Pset_StairFlightCommon`` with riser
    0.175 m and tread 0.28 m, no width). With ``extra_storeys``: a Basement (-3 m) with four walls
    and no stair, and a Roof (7 m) of two gable walls that close no ring. ``lifts``: ``(x, y, dx,
    dy, kind)`` transport elements contained in Ground, 6.5 m high (through both storeys).
    """
    b = ModelBuilder(name="Stairs")
    ground = b.storey("Ground", 0.0)
    first = b.storey("First", 3.5)
    _, east, _, west = b.box_walls(ground, 0, 0, 16, 10, thickness=0.3, external=True)
    inner = b.wall(ground, (11, 0.3), (11, 9.7), name="Enclosure", thickness=0.2, external=False)
    b.door(ground, wall=inner, offset=4.0, width=1.0, name="Stair Door G", external=False)
    b.door(ground, wall=west, offset=4.0, width=1.8, name="Main Entrance", external=True)
    b.door(ground, wall=east, offset=2.0, width=1.0, name="Stair Exit", external=True)
    b.space(ground, "G01", (0.3, 0.3, 10.8, 9.7), long_name="Lobby")
    b.space(ground, "G02", (11.0, 0.3, 15.7, 9.7), long_name="Stair")
    _, _, north1, _ = b.box_walls(
        first, 0, 0, 16, 10, names=("G1-S", "G1-E", "G1-N", "G1-W"), thickness=0.3, external=True
    )
    inner1 = b.wall(first, (11, 0.3), (11, 9.7), name="Enclosure 1", thickness=0.2, external=False)
    b.door(first, wall=inner1, offset=4.0, width=1.0, name="Stair Door 1", external=False)
    b.door(first, wall=north1, offset=3.0, width=0.9, name="Balcony", external=True)
    b.space(first, "101", (0.3, 0.3, 10.8, 9.7), long_name="Office")
    x, y, angle, length, width = flight
    if psets is None:
        psets = {"Pset_StairFlightCommon": {"RiserHeight": 0.175, "TreadLength": 0.28, "NumberOfRiser": 20}}
    b.stair(ground, at=(x, y), angle=angle, length=length, width=width, rise=3.3, name="Egress Stair", psets=psets)
    for k, (lx, ly, dx, dy, kind) in enumerate(lifts):
        b.lift(ground, at=(lx, ly), size=(dx, dy), height=6.5, name=f"Lift {k + 1}", kind=kind)
    if extra_storeys:
        basement = b.storey("Basement", -3.0)
        b.box_walls(basement, 0, 0, 16, 10, names=("B-S", "B-E", "B-N", "B-W"), thickness=0.3, external=True)
        roof = b.storey("Roof", 7.0)
        b.wall(roof, (0, 10), (0, 0), name="Gable W", thickness=0.3)
        b.wall(roof, (16, 0), (16, 10), name="Gable E", thickness=0.3)
    return b.write(path)


SHAFTS = ((3.0, 14.0, 1.5, 1.5), (23.0, 2.0, 2.15, 2.4), (13.0, 16.0, 1.2, 1.5), (6.0, 4.0, 0.75, 0.75))
"""The office's shafts: (x0, y0, width, height) of each box of 0.15 m walls, outer faces."""


def office_model(path: Path) -> Path:
    """A real office floor, 30 x 20 m on storey "Level 1": what real exporters write, shafts included.

    0.3 m exterior walls (``IsExternal = TRUE``); a corridor y = 9..11 between 0.1 m partitions
    (``FALSE``), offices and a meeting room south of it, offices and a kitchen north of it, each
    with a door to the corridor. Four closed shafts (:data:`SHAFTS`) of 0.15 m walls and no door,
    as every real floor has (a lift, risers, a duct): 1.85 x 2.1, 1.2 x 1.2, 0.9 x 1.2 and
    0.45 x 0.45 m inside, 3.9 m2 down to 0.2 m2. Exterior doors: ``Main Entrance`` (2 m, west
    wall, into the corridor, space "Lobby"), ``Fire Exit East`` (1 m, east wall, FireExit) and a
    Revit-named door (``M_Single-Flush:0915 x 2134mm:203311``, Tag = its element id) in the south
    wall of "Office 2". Spaces have numbers as Name (101, ...) and LongNames; the two open offices
    share the LongName "Open Office" (spaces 104 and 105).
    """
    b = ModelBuilder(name="Office")
    st = b.storey("Level 1", 0.0)
    south, east, _north, west = b.box_walls(
        st, 0, 0, 30, 20, names=("Ext-S", "Ext-E", "Ext-N", "Ext-W"), thickness=0.3, external=True
    )
    cs = b.wall(st, (0.3, 9.0), (29.7, 9.0), name="Corridor-S", thickness=0.1, external=False)
    cn = b.wall(st, (29.7, 11.0), (0.3, 11.0), name="Corridor-N", thickness=0.1, external=False)
    for i, x in enumerate((10.0, 20.0)):
        b.wall(st, (x, 0.3), (x, 8.9), name=f"Part-S{i + 1}", thickness=0.1, external=False)
        b.wall(st, (x, 11.1), (x, 19.7), name=f"Part-N{i + 1}", thickness=0.1, external=False)
    for k, (x0, y0, w, h) in enumerate(SHAFTS):
        b.box_walls(
            st, x0, y0, x0 + w, y0 + h, names=tuple(f"Shaft{k + 1}-{s}" for s in "SENW"), thickness=0.15, external=False
        )
    b.door(st, wall=west, offset=9.0, width=2.0, name="Main Entrance", external=True)  # W runs south: y = 11 .. 9
    b.door(st, wall=east, offset=9.5, width=1.0, name="Fire Exit East", external=True, fire_exit=True)
    b.door(
        st,
        wall=south,
        offset=14.0,
        width=0.915,
        name="M_Single-Flush:0915 x 2134mm:203311",
        tag="203311",
        external=True,
    )
    for i, off in enumerate((4.0, 14.0, 24.0)):
        b.door(st, wall=cs, offset=off, width=0.9, name=f"Office door S{i + 1}", external=False)
        b.door(st, wall=cn, offset=off, width=0.9, name=f"Office door N{i + 1}", external=False)
    rooms = [
        ("100", "Lobby", (0.3, 9.1, 29.7, 11.0)),
        ("101", "Office 1", (0.3, 0.3, 10.0, 8.9)),
        ("102", "Office 2", (10.1, 0.3, 20.0, 8.9)),
        ("103", "Meeting Room", (20.1, 0.3, 29.7, 8.9)),
        ("104", "Open Office", (0.3, 11.1, 10.0, 19.7)),
        ("105", "Open Office", (10.1, 11.1, 20.0, 19.7)),
        ("106", "Kitchen", (20.1, 11.1, 29.7, 19.7)),
    ]
    for number, long_name, rect in rooms:
        b.space(st, number, rect, long_name=long_name)
    return b.write(path)
