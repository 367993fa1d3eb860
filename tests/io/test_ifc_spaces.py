"""IfcSpace footprints from every representation IFC uses for rooms, checked against the model's areas.

Each test builds a storey (a 24 x 16 m box of walls with a door, so the reader accepts it) and
rooms written with ``ifcopenshell.api`` and raw entities: an open-plan office round two columns
(``IfcArbitraryProfileDefWithVoids``), an IFC4 ``IfcIndexedPolyCurve`` with an arc, a rectangle,
a circle, a composite profile and a Brep-only room, each placed by its profile's ``Position``,
its solid's and its own. Each footprint is measured against its exact area (within 1 %) and where
it lies; the warning for a footprint the model's own area disagrees with names both areas.
"""

from __future__ import annotations

import math

import ifcopenshell
import ifcopenshell.api.aggregate
import ifcopenshell.api.geometry
import ifcopenshell.api.profile
import ifcopenshell.api.pset
import ifcopenshell.api.root
import numpy as np
import pytest
from shapely.geometry import Point, box

from asi_design.cli.validate import _facts
from asi_design.io import _ifc_geometry as geo
from asi_design.io import _ifc_model as mdl
from asi_design.io import _ifc_spaces as ifc_spaces
from asi_design.io._ifc_profiles import ARC_STEP_DEG, arc_through
from asi_design.io.ifc_plan import CUT_HEIGHT, read_ifc
from asi_design.plan.summary import summary
from tests.io.ifc_models import ModelBuilder

W, H = 24.0, 16.0  # the storey's outline, metres
# The open-plan office: a U (18 x 10 m less its 6 x 6 m courtyard notch) round two 0.4 m columns.
U_OUTLINE = [(1, 1), (19, 1), (19, 11), (13, 11), (13, 5), (7, 5), (7, 11), (1, 11)]
COLUMNS = [[(3, 3), (3.4, 3), (3.4, 3.4), (3, 3.4)], [(16, 3), (16.4, 3), (16.4, 3.4), (16, 3.4)]]
U_AREA = 18 * 10 - 6 * 6 - 2 * 0.4 * 0.4  # 143.68 m2


class _Storey:
    """A model with one storey of walls and a door; rooms are added with :meth:`room`, then read."""

    def __init__(self, unit: str = "METRE") -> None:
        self.b = ModelBuilder(unit=unit)
        self.f, self.k = self.b.f, self.b.k
        self.st = self.b.storey("Ground", 0.0)
        south, *_ = self.b.box_walls(self.st, 0, 0, W, H)
        self.b.door(self.st, wall=south, offset=20.0, width=1.0, name="Front")

    # ------------------------------------------------------------------ raw entities, metres in
    def pt(self, x: float, y: float, z: float | None = None):
        c = (x * self.k, y * self.k) if z is None else (x * self.k, y * self.k, z * self.k)
        return self.f.createIfcCartesianPoint(c)

    def place2d(self, x: float = 0.0, y: float = 0.0, angle: float = 0.0):
        a = math.radians(angle)
        return self.f.createIfcAxis2Placement2D(self.pt(x, y), self.f.createIfcDirection((math.cos(a), math.sin(a))))

    def polyline(self, pts):
        return self.f.createIfcPolyline([self.pt(x, y) for x, y in [*pts, pts[0]]])

    def room(self, name: str, items, *, at=(0.0, 0.0), angle: float = 0.0, rep_type: str = "SweptSolid", psets=None):
        """An IfcSpace on the storey whose Body is ``items``, placed at ``at`` turned by ``angle`` degrees."""
        api = ifcopenshell.api
        sp = api.root.create_entity(self.f, ifc_class="IfcSpace", name=name)
        api.aggregate.assign_object(self.f, products=[sp], relating_object=self.st)
        rep = self.f.createIfcShapeRepresentation(self.b.body, "Body", rep_type, list(items))
        api.geometry.assign_representation(self.f, product=sp, representation=rep)
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        matrix = np.array([[c, -s, 0, at[0]], [s, c, 0, at[1]], [0, 0, 1, 0], [0, 0, 0, 1.0]])
        api.geometry.edit_object_placement(self.f, product=sp, matrix=matrix)
        for pset, props in (psets or {}).items():
            if pset.startswith("Qto_"):
                q = api.pset.add_qto(self.f, product=sp, name=pset)
                api.pset.edit_qto(self.f, qto=q, properties=props)
            else:
                p = api.pset.add_pset(self.f, product=sp, name=pset)
                api.pset.edit_pset(self.f, pset=p, properties=props)
        return sp

    def extrusion(self, profile, *, depth: float = 2.5, at=(0.0, 0.0, 0.0), direction=(0.0, 0.0, 1.0)):
        """An IfcExtrudedAreaSolid of ``profile``, its Position at ``at`` (metres)."""
        pos = self.f.createIfcAxis2Placement3D(self.pt(*at), None, None)
        return self.f.createIfcExtrudedAreaSolid(profile, pos, self.f.createIfcDirection(direction), depth * self.k)

    def footprints(self, tmp_path) -> dict[str, ifc_spaces.Footprint]:
        """Every room's footprint as the reader takes it, by Name (after a round trip through the file)."""
        model = ifcopenshell.open(str(self.b.write(tmp_path / "spaces.ifc")))
        (st,) = mdl.storeys(model)
        spaces = mdl.storey_elements(st, "IfcSpace")
        shapes = geo.shapes(model, spaces)
        found = ifc_spaces.footprints(model, spaces, st.floor_z + CUT_HEIGHT, shapes, mdl.unit_scale(model))
        return {f.entity.Name: f for f in found}


def _u_profile(s: _Storey):
    return ifcopenshell.api.profile.add_arbitrary_profile_with_voids(
        s.f,
        outer_profile=[(x * s.k, y * s.k) for x, y in [*U_OUTLINE, U_OUTLINE[0]]],
        inner_profiles=[[(x * s.k, y * s.k) for x, y in [*c, c[0]]] for c in COLUMNS],
    )


def _faceted_prism(s: _Storey, outer, holes, z0: float, z1: float):
    """An IfcFacetedBrep of the prism over ``outer`` less ``holes`` from ``z0`` to ``z1`` (metres)."""
    f = s.f

    def loop(pts, z, flip=False):
        pts = list(reversed(pts)) if flip else list(pts)
        return f.createIfcPolyLoop([s.pt(x, y, z) for x, y in pts])

    faces = []
    for z, flip in ((z0, True), (z1, False)):  # bottom faces down, top faces up
        bounds = [f.createIfcFaceOuterBound(loop(outer, z, flip), True)]
        bounds += [f.createIfcFaceBound(loop(h, z, not flip), True) for h in holes]
        faces.append(f.createIfcFace(bounds))
    for ring, outward in [(outer, True), *((h, False) for h in holes)]:
        for (x0, y0), (x1, y1) in zip(ring, ring[1:] + ring[:1]):
            quad = [(x0, y0, z0), (x1, y1, z0), (x1, y1, z1), (x0, y0, z1)]
            quad = quad if outward else quad[::-1]
            faces.append(
                f.createIfcFace([f.createIfcFaceOuterBound(f.createIfcPolyLoop([s.pt(*q) for q in quad]), True)])
            )
    return f.createIfcFacetedBrep(f.createIfcClosedShell(faces))


# ---------------------------------------------------------------------- each profile, its exact area
def test_open_plan_office_round_two_columns(tmp_path):
    """The issue's case: an IfcArbitraryProfileDefWithVoids is its outer boundary less its voids
    (triangulated and cut, it came out as one column's 0.16 m2)."""
    s = _Storey()
    s.room("Open Office", [s.extrusion(_u_profile(s))])
    f = s.footprints(tmp_path)["Open Office"]
    assert f.area == pytest.approx(U_AREA, rel=0.01)
    assert f.polygon.bounds == pytest.approx((1, 1, 19, 11))
    assert len(f.polygon.interiors) == 2 and not f.polygon.contains(Point(3.2, 3.2))  # a column
    assert not f.polygon.contains(Point(10, 8))  # the notch of the U
    assert f.how == "IfcExtrudedAreaSolid of IfcArbitraryProfileDefWithVoids"


def test_indexed_poly_curve_with_an_arc(tmp_path):
    """IFC4's IfcIndexedPolyCurve: straight IfcLineIndex runs and an IfcArcIndex, the circular arc
    through three points: an 8 x 6 m room with a half-round bay of radius 2 m bulging out east."""
    s = _Storey()
    pts = [(2, 2), (10, 2), (10, 3), (12, 5), (10, 7), (10, 8), (2, 8)]
    plist = s.f.createIfcCartesianPointList2D([(x * s.k, y * s.k) for x, y in pts])
    segments = [
        s.f.createIfcLineIndex((1, 2, 3)),
        s.f.createIfcArcIndex((3, 4, 5)),
        s.f.createIfcLineIndex((5, 6, 7, 1)),
    ]
    curve = s.f.createIfcIndexedPolyCurve(plist, segments, False)
    s.room("Bay", [s.extrusion(s.f.createIfcArbitraryClosedProfileDef("AREA", None, curve))])
    f = s.footprints(tmp_path)["Bay"]
    exact = 8 * 6 + math.pi * 2**2 / 2  # 54.28 m2; bulging in instead would be 41.7
    assert f.area == pytest.approx(exact, rel=0.01)
    assert f.polygon.bounds == pytest.approx((2, 2, 12, 8), abs=1e-6)
    assert f.how == "IfcExtrudedAreaSolid of IfcArbitraryClosedProfileDef"


def test_arc_through_three_points_bends_the_way_they_go():
    """Sampled every ARC_STEP_DEG at most, from the first point through the second to the third,
    clockwise or anticlockwise as they say."""
    ccw = arc_through((1, 0), (0, 1), (-1, 0))  # the upper half, anticlockwise
    cw = arc_through((1, 0), (0, -1), (-1, 0))  # the lower half, clockwise
    assert ccw[:, 1].min() >= -1e-12 and cw[:, 1].max() <= 1e-12
    assert np.hypot(ccw[:, 0], ccw[:, 1]) == pytest.approx(np.ones(len(ccw)))
    assert len(ccw) - 1 == math.ceil(180 / ARC_STEP_DEG)
    assert arc_through((0, 0), (1, 1), (2, 2)).tolist() == [[0, 0], [2, 2]]  # on a line: straight


def test_rectangle_with_every_position_applied(tmp_path):
    """IfcRectangleProfileDef about its Position (here 3 x 2 m centred at (2, 1), turned 90
    degrees), in a solid moved by its own Position, in a space placed at (14, 2) turned 90 degrees:
    the 2 x 3 room lands where the three placements together put it."""
    s = _Storey()
    rect = s.f.createIfcRectangleProfileDef("AREA", None, s.place2d(2, 1, 90.0), 3 * s.k, 2 * s.k)
    s.room("Store", [s.extrusion(rect, at=(1.0, 0.0, 0.0))], at=(14.0, 2.0), angle=90.0)
    f = s.footprints(tmp_path)["Store"]
    # profile: x 1..3, y -0.5..2.5 after its Position; +1 in x by the solid; the space's turn
    # (x, y) -> (-y, x) and move by (14, 2): x 11.5..14.5, y 4..6
    assert f.area == pytest.approx(6.0, rel=1e-6)
    assert f.polygon.bounds == pytest.approx((11.5, 4.0, 14.5, 6.0), abs=1e-6)
    assert f.how == "IfcExtrudedAreaSolid of IfcRectangleProfileDef"


def test_circle_in_a_millimetre_model(tmp_path):
    """IfcCircleProfileDef, radius 3 m, in a millimetre file: 28.27 m2 in metres, where it stands."""
    s = _Storey(unit="MILLIMETRE")
    s.room("Rotunda", [s.extrusion(s.f.createIfcCircleProfileDef("AREA", None, s.place2d(12, 8), 3 * s.k))])
    f = s.footprints(tmp_path)["Rotunda"]
    assert f.area == pytest.approx(math.pi * 9, rel=0.01)
    assert f.polygon.centroid.coords[0] == pytest.approx((12, 8), abs=1e-6)
    assert f.how == "IfcExtrudedAreaSolid of IfcCircleProfileDef"


def test_composite_profile_is_the_union_of_its_profiles(tmp_path):
    """IfcCompositeProfileDef of a 6 x 4 and a 3 x 8 m rectangle overlapping 3 x 4 m: an L of 36 m2."""
    s = _Storey()
    a = s.f.createIfcRectangleProfileDef("AREA", None, s.place2d(5, 4), 6 * s.k, 4 * s.k)  # x 2..8, y 2..6
    b = s.f.createIfcRectangleProfileDef("AREA", None, s.place2d(3.5, 6), 3 * s.k, 8 * s.k)  # x 2..5, y 2..10
    s.room("Ell", [s.extrusion(s.f.createIfcCompositeProfileDef("AREA", None, [a, b], None))])
    f = s.footprints(tmp_path)["Ell"]
    assert f.area == pytest.approx(6 * 4 + 3 * 8 - 3 * 4, rel=0.01)
    assert f.polygon.bounds == pytest.approx((2, 2, 8, 10))
    assert f.how == "IfcExtrudedAreaSolid of IfcCompositeProfileDef"


def test_brep_only_room_is_cut_at_the_storey_height(tmp_path):
    """A room given only as an IfcFacetedBrep (the U round its columns again) is triangulated and
    cut at floor + 1.2 m; a second one standing on a 1.5 m plinth (not reaching the cut) is projected."""
    s = _Storey()
    s.room("Brep Office", [_faceted_prism(s, U_OUTLINE, COLUMNS, 0.0, 2.5)], rep_type="Brep")
    s.room("High", [_faceted_prism(s, [(20, 12), (23, 12), (23, 15), (20, 15)], [], 1.5, 2.5)], rep_type="Brep")
    found = s.footprints(tmp_path)
    f = found["Brep Office"]
    assert f.area == pytest.approx(U_AREA, rel=0.01)
    assert len(f.polygon.interiors) == 2 and f.polygon.bounds == pytest.approx((1, 1, 19, 11), abs=1e-6)
    assert f.how == "IfcFacetedBrep cut at z = 1.20 m"
    high = found["High"]
    assert high.area == pytest.approx(9.0, rel=0.01) and high.how.startswith("IfcFacetedBrep projected")


def test_a_room_of_two_pieces_is_their_union(tmp_path):
    """A Brep room of two separate prisms (a room split by a lift core) is both pieces, not the larger."""
    s = _Storey()
    pieces = [_faceted_prism(s, [(2, 12), (6, 12), (6, 15), (2, 15)], [], 0.0, 2.5)]  # 12 m2
    pieces.append(_faceted_prism(s, [(8, 12), (10, 12), (10, 15), (8, 15)], [], 0.0, 2.5))  # 6 m2
    s.room("Split", pieces, rep_type="Brep")
    f = s.footprints(tmp_path)["Split"]
    assert f.polygon.geom_type == "MultiPolygon" and f.area == pytest.approx(18.0, rel=0.01)


def test_an_oblique_extrusion_is_cut_where_it_stands_at_the_cut(tmp_path):
    """An extrusion leaning 1 m east per metre up: its section at 1.2 m is the profile moved 1.2 m east."""
    s = _Storey()
    rect = s.f.createIfcRectangleProfileDef("AREA", None, s.place2d(5, 5), 2 * s.k, 2 * s.k)
    lean = (1 / math.sqrt(2), 0.0, 1 / math.sqrt(2))
    s.room("Lean", [s.extrusion(rect, depth=2.5 * math.sqrt(2), direction=lean)])
    f = s.footprints(tmp_path)["Lean"]
    assert f.polygon.bounds == pytest.approx((5.2, 4, 7.2, 6), abs=1e-6)


# ---------------------------------------------------------------------- the model's own areas
def test_a_recorded_area_that_disagrees_is_a_warning(tmp_path):
    """Qto_SpaceBaseQuantities and a Revit Area: a footprint more than 10 % off the area closest
    to it is an F132 warning naming the room, both areas and the profile; one within is not."""
    s = _Storey()
    office = s.room("140", [s.extrusion(_u_profile(s))], psets={"PSet_Revit_Dimensions": {"Area": 220.8}})
    office.LongName = "Open Office"
    rect = s.f.createIfcRectangleProfileDef("AREA", None, s.place2d(21.5, 13.5), 3 * s.k, 4 * s.k)  # 12 m2
    s.room(
        "Near",
        [s.extrusion(rect)],
        psets={"Qto_SpaceBaseQuantities": {"NetFloorArea": 11.4, "GrossFloorArea": 13.0}},  # -5 %, +8 %
    )
    plan = read_ifc(s.b.write(tmp_path / "recorded.ifc"), hiding_spaces=["Open Office", "Near"])
    (f132,) = [n for n in plan.provenance if getattr(n, "code", "") == "F132"]
    assert f132.level == "warning" and f132.where == f"IfcSpace {office.GlobalId}"
    assert f132.message == (
        "room 'Open Office' (140) has a footprint of 143.7 m2 (the model records 220.8 m2 in "
        "PSet_Revit_Dimensions.Area), 35% less; read from IfcExtrudedAreaSolid of IfcArbitraryProfileDefWithVoids"
    )
    assert Point(f132.at).within(plan.hiding_places[0].area)
    assert [h.area.area for h in plan.hiding_places] == [pytest.approx(U_AREA), pytest.approx(12.0)]
    notes = [n for n in plan.provenance if isinstance(n, str)]
    assert (
        "space 'Near' (Near): 12.0 m2 (IfcExtrudedAreaSolid of IfcRectangleProfileDef; the model records 11.4 m2)"
        in notes
    )
    assert (
        "IfcSpace footprints: 2 spaces, 155.7 m2 at the cut; the model records 232.2 m2 for the 2 with an area "
        "(their footprints 155.7 m2)" in notes
    )
    sp = summary(plan)["spaces"]  # validate's summary: the storey's space total beside its floor
    assert sp["count"] == 2 and sp["recorded_count"] == 2
    assert sp["footprint_m2"] == pytest.approx(U_AREA + 12.0, abs=1e-3) and sp["recorded_m2"] == pytest.approx(232.2)
    assert sp["floor_m2"] == pytest.approx(plan.area, abs=1e-3)
    text = "\n".join(_facts(summary(plan)))
    assert "spaces          2 IfcSpace(s), 155.7 m2 of the" in text and "the model records 232.2 m2 for 2" in text


def test_a_small_room_measured_to_the_wall_centres_is_no_warning(tmp_path):
    """The Revit duplex measures its rooms as if to the walls' centre lines: a 2 x 1.5 m bathroom recorded
    as 2.24 x 1.74 m is 30 % more, but a 0.12 m band along its outline; a 10 x 10 m room
    recorded 12 % more (a band 0.3 m wide) and a 2 x 1.5 m one recorded 6 m2 are warnings."""
    s = _Storey()
    for name, (x, y, w, h), area in (
        ("Bath", (3, 13, 2, 1.5), 2.24 * 1.74),
        ("Hall", (7, 3, 10, 10), 112.0),
        ("Closet", (20, 13, 2, 1.5), 6.0),
    ):
        rect = s.f.createIfcRectangleProfileDef("AREA", None, s.place2d(x, y), w * s.k, h * s.k)
        s.room(name, [s.extrusion(rect)], psets={"PSet_Revit_Dimensions": {"Area": area}})
    found = s.footprints(tmp_path)
    assert {name: f.disagrees for name, f in found.items()} == {"Bath": False, "Hall": True, "Closet": True}
    assert found["Bath"].recorded == (pytest.approx(2.24 * 1.74), "PSet_Revit_Dimensions.Area")


def test_rooms_doors_and_hiding_places_share_one_footprint(tmp_path):
    """The U office is the hiding place (its whole floor, 143.7 m2, not a column's square) and the
    room the front door is named after: both from the same footprint."""
    s = _Storey()
    office = s.room("Open Office", [s.extrusion(_u_profile(s))])
    s.b.boundary(office, s.b.door(s.st, at=(15.0, 0.0), width=1.0))  # unnamed, south wall, into the office
    plan = read_ifc(s.b.write(tmp_path / "shared.ifc"), hiding_usage="office")
    (hide,) = plan.hiding_places
    assert hide.id == "hide-open-office" and hide.area.area == pytest.approx(U_AREA)
    assert {e.id for e in plan.exits} == {"front", "open-office"}
    assert plan.exit("open-office").meta["space"] == "Open Office"
    assert box(1, 1, 19, 11).contains(hide.area) and not hide.area.contains(Point(3.2, 3.2))


# ---------------------------------------------------------------------- curves and profiles the exporters write
def _d_curve(f, *, sense: bool, by_points: bool):
    """The right half of a radius-2 circle about the origin and its diameter on the y axis: an
    IfcCompositeCurve of a line and an IfcTrimmedCurve of an IfcCircle, trimmed by cartesian points or
    by parameter in degrees, drawn anticlockwise (``sense``) or clockwise from the other end."""
    circle = f.createIfcCircle(f.createIfcAxis2Placement2D(f.createIfcCartesianPoint((0.0, 0.0)), None), 2.0)
    ends = [f.createIfcCartesianPoint((0.0, -2.0)), f.createIfcCartesianPoint((0.0, 2.0))]
    params = [f.createIfcParameterValue(-90.0), f.createIfcParameterValue(90.0)]
    trims = ends if by_points else params
    t1, t2 = (trims[0], trims[1]) if sense else (trims[1], trims[0])
    arc = f.createIfcTrimmedCurve(circle, [t1], [t2], sense, "CARTESIAN" if by_points else "PARAMETER")
    line = f.createIfcPolyline([ends[1], ends[0]])
    segs = [
        f.createIfcCompositeCurveSegment("CONTINUOUS", True, line),
        f.createIfcCompositeCurveSegment("CONTINUOUS", sense, arc),
    ]
    return f.createIfcCompositeCurve(segs, False)


@pytest.mark.parametrize("sense", [True, False])
@pytest.mark.parametrize("by_points", [True, False])
def test_trimmed_circles_in_a_composite_curve(sense, by_points):
    """A half disc from a composite curve: 2 pi m2 on the right of its diameter, however it is trimmed."""
    from asi_design.io._ifc_profiles import profile_region

    f = ifcopenshell.file(schema="IFC4")
    profile = f.createIfcArbitraryClosedProfileDef("AREA", None, _d_curve(f, sense=sense, by_points=by_points))
    region = profile_region(profile, radians_per_unit=math.pi / 180)
    assert region.area == pytest.approx(2 * math.pi, rel=0.01)
    assert region.bounds == pytest.approx((0, -2, 2, 2), abs=1e-6)


def test_derived_rounded_and_hollow_profiles():
    """IfcDerivedProfileDef (its parent scaled 2x and moved), rounded and hollow rectangles, a
    hollow circle and an ellipse: each its exact area within 1 %."""
    from asi_design.io._ifc_profiles import profile_region

    f = ifcopenshell.file(schema="IFC4")

    def at(x=0.0, y=0.0):
        return f.createIfcAxis2Placement2D(f.createIfcCartesianPoint((x, y)), None)

    rect = f.createIfcRectangleProfileDef("AREA", None, at(), 3.0, 2.0)
    op = f.createIfcCartesianTransformationOperator2D(None, None, f.createIfcCartesianPoint((10.0, 0.0)), 2.0)
    derived = profile_region(f.createIfcDerivedProfileDef("AREA", None, rect, op, None))
    assert derived.area == pytest.approx(24.0) and derived.bounds == pytest.approx((7, -2, 13, 2))
    rounded = f.createIfcRoundedRectangleProfileDef("AREA", None, at(), 4.0, 2.0, 0.5)
    assert profile_region(rounded).area == pytest.approx(8 - (4 - math.pi) * 0.25, rel=0.01)
    hollow = f.createIfcRectangleHollowProfileDef("AREA", None, at(), 4.0, 2.0, 0.25, None, None)
    assert profile_region(hollow).area == pytest.approx(8 - 3.5 * 1.5, rel=0.01)
    ring = f.createIfcCircleHollowProfileDef("AREA", None, at(), 2.0, 0.5)
    assert profile_region(ring).area == pytest.approx(math.pi * (4 - 2.25), rel=0.01)
    oval = f.createIfcEllipseProfileDef("AREA", None, at(5, 5), 3.0, 1.0)
    assert profile_region(oval).area == pytest.approx(math.pi * 3, rel=0.01)


def test_a_mapped_room_and_a_profile_not_read_fall_where_they_stand(tmp_path):
    """An IfcMappedItem's mapping moves its extrusion; an upright profile (a section extruded
    sideways, as the duplex's stair rooms are) is cut from the triangulated solid instead, same area."""
    s = _Storey()
    f = s.f
    rect = f.createIfcRectangleProfileDef("AREA", None, s.place2d(0, 0), 2 * s.k, 2 * s.k)
    source = f.createIfcRepresentationMap(
        f.createIfcAxis2Placement3D(s.pt(0, 0, 0), None, None),
        f.createIfcShapeRepresentation(s.b.body, "Body", "SweptSolid", [s.extrusion(rect)]),
    )
    target = f.createIfcCartesianTransformationOperator3D(None, None, s.pt(6, 6, 0), None, None)
    s.room("Mapped", [f.createIfcMappedItem(source, target)], rep_type="MappedRepresentation")
    upright = f.createIfcRectangleProfileDef("AREA", None, s.place2d(1.5, 1.25), 3 * s.k, 2.5 * s.k)  # y-z section
    pos = f.createIfcAxis2Placement3D(
        s.pt(15, 6, 0), f.createIfcDirection((1.0, 0, 0)), f.createIfcDirection((0, 1.0, 0))
    )
    sideways = f.createIfcExtrudedAreaSolid(upright, pos, f.createIfcDirection((0, 0, 1.0)), 4 * s.k)
    s.room("Upright", [sideways])
    found = s.footprints(tmp_path)
    assert found["Mapped"].polygon.bounds == pytest.approx((5, 5, 7, 7))
    assert found["Mapped"].how == "IfcExtrudedAreaSolid of IfcRectangleProfileDef"
    up = found["Upright"]
    assert up.area == pytest.approx(4 * 3, rel=0.01) and up.polygon.bounds == pytest.approx((15, 6, 19, 9), abs=1e-6)
    assert up.how == "IfcExtrudedAreaSolid (its profile does not lie level) cut at z = 1.20 m"
