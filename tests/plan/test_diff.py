"""plan_differences: equal plans written differently agree; each kind of change is reported."""

from __future__ import annotations

import shapely
from shapely import affinity
from shapely.geometry import Polygon

from asi_design.plan.diff import geometry_differences, plan_differences
from asi_design.plan.floorplan import Door, ElementSpec, Exit, HidingPlace, Obstacle, Spawn, Wall
from tests.conftest import build_small_plan


def _exits(plan, **changes):
    return tuple(
        Exit(**{**dict(id=e.id, at=e.at, width=e.width, role=e.role), **changes.get(e.id, {})}) for e in plan.exits
    )


def test_same_plan_has_no_differences():
    assert plan_differences(build_small_plan(), build_small_plan()) == []


def test_same_building_written_differently_is_equal():
    a = build_small_plan()
    # outline starting at another corner and clockwise; the wall as a polygon; hiding place rotated
    b = a.replace(
        outline=Polygon([(20, 10), (20, 0), (0, 0), (0, 10)]),
        walls=(Wall(area=shapely.box(9.925, 0, 10.075, 10)),),
        hiding_places=(HidingPlace(id="hide-1", area=Polygon([(16, 9), (12, 9), (12, 6), (16, 6)]), capacity=5),),
    )
    assert plan_differences(a, b) == []


def test_moved_exit_is_reported_beyond_tolerance_only():
    a = build_small_plan()
    near = a.replace(exits=_exits(a, **{"exit-1": {"at": (15.005, 0)}}))
    far = a.replace(exits=_exits(a, **{"exit-1": {"at": (15.5, 0)}}))
    assert plan_differences(a, near) == []
    diffs = plan_differences(a, far)
    assert "exits[exit-1].at: (15, 0) vs (15.5, 0), 0.500 m apart" in diffs
    assert any(d.startswith("exterior walls:") for d in diffs)  # the opening moved with it
    assert plan_differences(a, far, tol=1.0) == []


def test_exit_ids_roles_widths_and_order():
    a = build_small_plan()
    renamed = a.replace(exits=_exits(a, **{"exit-1": {"id": "exit-9"}}))
    assert plan_differences(a, renamed)[:2] == [
        "exits[exit-1]: only in the first plan",
        "exits[exit-9]: only in the second plan",
    ]
    wider = a.replace(exits=_exits(a, **{"exit-1": {"width": 1.6}}))
    assert "exits[exit-1].width: 1 vs 1.6 m" in plan_differences(a, wider)
    swapped = a.replace(exits=tuple(reversed(a.exits)))
    assert plan_differences(a, swapped) == ["exit order: ['entrance', 'exit-1'] vs ['exit-1', 'entrance']"]
    role = a.replace(exits=_exits(a, entrance={"role": "exit"}))
    assert "exits[entrance].role: main_entrance vs exit" in plan_differences(a, role)


def test_doors_hiding_places_obstacles_spawn_occupants_elements():
    a = build_small_plan()
    assert "doors: 1 vs 0" in plan_differences(a, a.replace(doors=()))
    moved = plan_differences(a, a.replace(doors=(Door(at=(10, 6), width=1.0),)))
    assert "doors[0].at: (10, 5) vs (10, 6), 1.000 m apart" in moved
    cap = plan_differences(
        a, a.replace(hiding_places=(HidingPlace(id="hide-1", area=a.hiding_places[0].area, capacity=6),))
    )
    assert cap == ["hiding_places[hide-1].capacity: 5 vs 6"]
    grown = HidingPlace(id="hide-1", area=affinity.scale(a.hiding_places[0].area, 1.2, 1.0), capacity=5)
    assert any(
        d.startswith("hiding_places[hide-1].area:") for d in plan_differences(a, a.replace(hiding_places=(grown,)))
    )
    o = Obstacle(area=shapely.box(2, 2, 3, 3))
    with_o = a.replace(obstacles=(o,))
    assert plan_differences(a, with_o) == ["obstacles: 0 vs 1"]
    glass = a.replace(obstacles=(Obstacle(area=o.area, blocks_sight=False),))
    assert plan_differences(with_o, glass) == ["obstacles[0].blocks_sight: True vs False"]
    assert plan_differences(a, a.replace(shooter_spawn=Spawn(center=(3, 5), size=(3, 3)))) == [
        "shooter_spawn.size: (4, 4) vs (3, 3), 1.414 m apart"
    ]
    assert plan_differences(a, a.replace(shooter_spawn=None)) == ["shooter_spawn: set vs none"]
    assert plan_differences(a, a.replace(occupant_count=11)) == ["occupants: 10 vs 11"]
    wing = a.replace(elements=(ElementSpec(kind="wing_wall", params={"at": [5, 5]}),))
    assert plan_differences(a, wing) == ["elements: [] vs ['wing_wall']"]


def test_wall_geometry_area_and_outline():
    a = build_small_plan()
    shifted = a.replace(walls=(Wall(path=((10.2, 0), (10.2, 10))),))
    diffs = plan_differences(a, shifted)
    assert any(d.startswith("interior walls: differ by") for d in diffs)
    assert "interior walls: boundaries up to 0.200 m apart" in diffs
    thicker = plan_differences(a, a.replace(exterior_thickness=0.4))
    assert "exterior thickness: 0.3 vs 0.4 m" in thicker and any(d.startswith("exterior walls:") for d in thicker)
    bigger = plan_differences(a, a.replace(outline=shapely.box(0, 0, 21, 10)))
    assert bigger[0] == "area: 200.000 vs 210.000 m2" and "outline: boundaries up to 1.000 m apart" in bigger


def test_geometry_differences_empty_and_tolerance():
    box = shapely.box(0, 0, 1, 1)
    assert geometry_differences("g", Polygon(), Polygon()) == []
    assert geometry_differences("g", box, Polygon()) == ["g: present vs empty"]
    assert geometry_differences("g", box, affinity.translate(box, 0.005)) == []
    assert geometry_differences("g", box, affinity.translate(box, 0.05)) == [
        "g: differ by 0.100 m2 (allowed 0.040)",
        "g: boundaries up to 0.050 m apart",
    ]
