"""Design elements: the contract, every registered type on the grid, and each built-in's behaviour."""

from __future__ import annotations

import importlib.util
import itertools
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import shapely
from scipy import ndimage

from asi_design.core.errors import AsiDesignError, GeometryError, PlanError, PluginError
from asi_design.elements.apply import apply_element, apply_elements, element_issues
from asi_design.elements.registry import ELEMENT_TYPES
from asi_design.elements.types import ElementResult, ElementType, Param, param
from asi_design.plan.floorplan import ElementSpec, Obstacle
from asi_design.testing import ElementCheckError, check_element, invalid_values, reference_plan, sample_params
from asi_design.world.raster import GridFrame, cells_touched, rasterize

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "plugin_bollards"


def _bollard_type() -> ElementType:
    """The example plugin's element, from the installed package if any, else from its source."""
    if importlib.util.find_spec("asi_design_bollards") is not None:
        import asi_design_bollards

        return asi_design_bollards.BOLLARD_ROW
    sys.path.insert(0, str(EXAMPLE))
    try:
        import asi_design_bollards

        return asi_design_bollards.BOLLARD_ROW
    finally:  # leave no trace: test_plugins installs the example and must import that copy
        sys.path.remove(str(EXAMPLE))
        for name in [m for m in sys.modules if m.startswith("asi_design_bollards")]:
            del sys.modules[name]


TYPES = dict(ELEMENT_TYPES.items())
TYPES.setdefault("bollard_row", _bollard_type())


def _spec_params(et: ElementType, seed: int = 0) -> dict:
    return sample_params(et, reference_plan(), np.random.default_rng(seed), randomise=False)


def _frame(g):
    return GridFrame(g.origin, g.cell, g.shape)


# ---------------------------------------------------------------------- every registered type
@pytest.mark.parametrize("kind", sorted(TYPES))
def test_element_keeps_the_contract(kind):
    check_element(TYPES[kind], samples=6, seed=3)


@pytest.mark.parametrize("kind", sorted(TYPES))
def test_element_changes_exactly_its_declared_layers(kind):
    et = TYPES[kind]
    base = reference_plan()
    plan = apply_element(base, et, _spec_params(et, seed=5))
    added = plan.obstacles[len(base.obstacles) :]
    assert added, "defaults must add geometry"
    g0, g1 = rasterize(base), rasterize(plan)
    ext = g0.wall_kind == 2
    under = np.zeros(g0.shape, bool)
    for ob in added:
        under |= cells_touched(ob.area, _frame(g0)) & ~ext
    assert under.sum() >= 4
    for layer, flag in zip(("blocks_shooter", "blocks_occupants", "blocks_sight"), et.flags):
        new, old = getattr(g1, layer), getattr(g0, layer)
        locked = any(ob.active_after > 0 for ob in added)
        if flag and layer in ("blocks_shooter", "blocks_sight") and locked:
            assert (g1.lock_time[under & ~old] == added[0].active_after).all()
            assert (new == old).all()  # a door that locks later is open at t = 0, to moves and sight
        elif flag:
            assert new[under].all(), layer
        else:
            assert (new == old).all(), layer  # a flag the element does not have: nothing changes anywhere
        assert not (new != old)[~under].any(), f"{layer} changed outside the element"


@pytest.fixture
def registered():
    """``registered(et)``: make ``et`` resolvable by kind for one test (the bollard from source)."""
    added = []

    def add(et: ElementType) -> None:
        if et.kind not in ELEMENT_TYPES:
            ELEMENT_TYPES.register(et.kind, et)
            added.append(et.kind)

    yield add
    for kind in added:
        ELEMENT_TYPES.unregister(kind)


@pytest.mark.parametrize("kind", sorted(TYPES))
def test_bad_parameter_errors_name_the_element_and_key(kind, registered):
    et = TYPES[kind]
    registered(et)
    good = _spec_params(et)
    ok = ElementSpec(kind=kind, params=good)
    for p in et.params:
        for bad in invalid_values(p)[:2]:
            plan = reference_plan().replace(
                elements=(ok, ElementSpec(kind=kind, params={**good, p.name: bad})), source="office.yaml"
            )
            with pytest.raises(PlanError) as info:
                apply_elements(plan)
            assert info.value.where.startswith(f"elements[1].{p.name}"), (p.name, bad, info.value.where)
            assert str(info.value).startswith(f"office.yaml: elements[1].{p.name}")


def test_unknown_kind_gives_did_you_mean_with_the_key_path():
    plan = reference_plan().replace(elements=(ElementSpec(kind="wingwall", params={"at": [6, 9]}),), source="a.yaml")
    with pytest.raises(PlanError) as info:
        apply_elements(plan)
    assert (
        str(info.value)
        == "a.yaml: elements[0].kind: unknown design element kind 'wingwall' (did you mean 'wing_wall'?)"
    )


def test_element_issues_lists_every_bad_element():
    plan = reference_plan().replace(
        elements=(
            ElementSpec(kind="wing_wall", params={"at": [6, 9], "length": -2}),
            ElementSpec(kind="glazed_partiton", params={}),
            ElementSpec(kind="lockable_room", params={"hiding_place": "hide-1"}),
            ElementSpec(kind="corridor_bend", params={"at": [9, 6], "depth": 3.0}),
        )
    )
    found = [(i.level, i.where, i.message) for i in element_issues(plan)]
    assert found == [
        ("error", "elements[0].length", "must be >= 0 (got -2)"),
        (
            "error",
            "elements[1].kind",
            "unknown design element kind 'glazed_partiton' (did you mean 'glazed_partition'?)",
        ),
        ("error", "elements[3].depth", "must leave 0.6 m of the 2 m corridor free (<= 1.4, got 3)"),
    ]
    assert element_issues(reference_plan()) == []


def test_out_of_range_message_is_exact():
    plan = reference_plan().replace(elements=(ElementSpec(kind="wing_wall", params={"at": [6, 9], "length": -1}),))
    with pytest.raises(PlanError, match=r"^elements\[0\]\.length: must be >= 0 \(got -1\)$"):
        apply_elements(plan)


def test_elements_from_a_yaml_file(small_yaml):
    from asi_design.io.registry import load_plan

    small_yaml.write_text(
        small_yaml.read_text() + "elements:\n  - {kind: wing_wall, at: [5, 7], length: 2, angle: 0}\n"
        "  - {kind: lockable_room, hiding_place: hide-1, delay: 12}\n"
    )
    plan = load_plan(small_yaml)
    out = apply_elements(plan)
    assert [o.kind for o in out.obstacles] == ["wing_wall", "lock"]
    assert out.obstacles[1].active_after == 12.0
    assert out.hiding_places[0].protected and not plan.hiding_places[0].protected
    assert out.elements == plan.elements  # kept as data
    small_yaml.write_text(small_yaml.read_text().replace("delay: 12", "delay: -3"))
    with pytest.raises(PlanError, match=r"small\.yaml: elements\[1\]\.delay: must be >= 0 \(got -3\)"):
        apply_elements(load_plan(small_yaml))


def test_apply_elements_is_pure_and_idempotent():
    base = reference_plan().replace(elements=(ElementSpec(kind="wing_wall", params={"at": [6, 9]}),))
    once = apply_elements(base)
    assert len(base.obstacles) == 0 and len(once.obstacles) == 1
    assert apply_elements(once) is once
    assert once.fingerprint() != base.fingerprint()
    assert apply_elements(reference_plan()) == reference_plan()  # no elements: unchanged
    with pytest.raises(AsiDesignError, match="changed after they were applied"):
        apply_elements(once.replace(elements=(ElementSpec(kind="wing_wall", params={"at": [7, 9]}),)))


# ---------------------------------------------------------------------- built-in behaviour
def test_wing_wall_geometry():
    plan = reference_plan()
    ww = TYPES["wing_wall"]
    a = apply_element(plan, ww, {"at": [6, 9], "length": 2.0, "angle": 0}).obstacles[-1].area
    assert math.isclose(a.area, 0.3) and a.bounds == pytest.approx((6.0, 8.925, 8.0, 9.075))
    b = apply_element(plan, ww, {"at": [6, 9], "length": 2.0, "angle": 90, "anchor": "center"}).obstacles[-1].area
    assert b.bounds == pytest.approx((5.925, 8.0, 6.075, 10.0))
    clipped = apply_element(plan, ww, {"at": [22, 9], "length": 5.0, "angle": 0}).obstacles[-1].area
    assert clipped.bounds[2] == pytest.approx(23.7)  # cut at the exterior wall's inner face
    assert apply_element(plan, ww, {"at": [6, 9], "length": 0}).obstacles == ()
    with pytest.raises(PlanError, match=r"elements\[0\]\.at: \(30, 9\) is not inside the building"):
        apply_element(plan, ww, {"at": [30, 9]})


def test_wing_wall_blocks_a_line_of_sight_on_the_grid():
    plan = reference_plan()
    out = apply_element(plan, TYPES["wing_wall"], {"at": [2, 8], "length": 4.0, "angle": 0})
    g = rasterize(out)
    row = g.world_to_cell(np.array([4.0, 8.0]))[0]
    cols = [g.world_to_cell(np.array([x, 8.0]))[1] for x in (2.1, 5.9)]
    assert g.blocks_sight[row, cols[0] : cols[1] + 1].all()
    assert (g.wall_kind[row, cols[0] : cols[1] + 1] == 1).all()  # the sensor sees an interior wall


def test_lockable_room_locks_the_door_from_the_delay():
    plan = reference_plan()
    out = apply_element(plan, TYPES["lockable_room"], {"hiding_place": "hide-1", "delay": 15})
    lock = out.obstacles[-1]
    assert (lock.blocks_shooter, lock.blocks_occupants, lock.blocks_sight, lock.active_after) == (
        True,
        False,
        True,
        15.0,
    )
    assert lock.area.contains(shapely.Point(18, 7))  # the room's door on the corridor
    assert [h.protected for h in out.hiding_places] == [True, False]
    g0, g = rasterize(plan), rasterize(out)
    door = tuple(g.world_to_cell(np.array([18.0, 7.0])))
    assert g.lock_time[door] == 15.0 and not g.blocks_shooter[door] and not g.blocks_occupants[door]
    assert g.hiding_protected == (True, False)
    assert g.hiding_protect_time == (15.0, math.inf)  # safe only once locked; hide-2 never
    assert not g.blocks_sight[door] and (g.blocks_sight == g0.blocks_sight).all()  # open until it locks
    # Only cells on the room's outline become lockable; nothing else about the shooter changes.
    locked = np.isfinite(g.lock_time)
    newly = locked & ~g0.blocks_shooter
    centres = g.cell_to_world(np.argwhere(newly))
    ring = plan.hiding_places[0].area.exterior
    assert newly.sum() >= 4 and (shapely.distance(ring, shapely.points(centres)) <= 0.15 + 0.25 * 0.75).all()
    assert (g.blocks_shooter == g0.blocks_shooter).all()
    assert (g.blocks_occupants == g0.blocks_occupants).all()
    # Once locked, the shooter cannot get from the corridor into the room.
    free_after = ~(g.blocks_shooter | locked)
    labels, _ = ndimage.label(free_after)
    corridor, room = g.world_to_cell(np.array([[10.0, 6.0], [18.0, 10.0]]))
    assert labels[tuple(corridor)] != labels[tuple(room)]
    labels0, _ = ndimage.label(~g.blocks_shooter)
    assert labels0[tuple(corridor)] == labels0[tuple(room)]


def test_lockable_room_without_walls_locks_its_outline():
    out = apply_element(
        reference_plan(), TYPES["lockable_room"], {"hiding_place": "hide-2", "delay": 0, "thickness": 0.3}
    )
    lock = out.obstacles[-1].area
    assert math.isclose(lock.area, 0.3 * (2 * (3 + 2)), rel_tol=1e-6)  # a 0.3 m band around 3 x 2 m
    g = rasterize(out)
    inside = tuple(g.world_to_cell(np.array([3.5, 2.0])))
    labels, _ = ndimage.label(~g.blocks_shooter)  # delay 0: locked from the start
    outside = tuple(g.world_to_cell(np.array([8.0, 2.0])))
    assert labels[inside] != labels[outside]


def test_lockable_room_unknown_hiding_place():
    with pytest.raises(
        PlanError,
        match=r"elements\[0\]\.hiding_place: no hiding place 'hide-3' in the plan \(did you mean 'hide-2' or 'hide-1'\?\)",
    ):
        apply_element(reference_plan(), TYPES["lockable_room"], {"hiding_place": "hide-3"})


def test_glazed_partition_blocks_movement_not_sight():
    plan = reference_plan()
    out = apply_element(plan, TYPES["glazed_partition"], {"path": [[2, 8], [8, 8], [8, 12]]})
    area = out.obstacles[-1].area
    assert math.isclose(area.area, 0.1 * 10.0, rel_tol=0.01)
    g0, g = rasterize(plan), rasterize(out)
    cells = cells_touched(area, _frame(g))
    assert g.blocks_occupants[cells].all() and g.blocks_shooter[cells].all()
    assert (g.blocks_sight == g0.blocks_sight).all()
    assert not g.blocks_sight[cells].any()


@pytest.mark.parametrize("style", ["chicane", "curve"])
def test_corridor_bend_breaks_the_sight_line_but_keeps_the_corridor_passable(style):
    plan = reference_plan()
    out = apply_element(plan, TYPES["corridor_bend"], {"at": [9, 6], "width": 1.85, "depth": 1.2, "style": style})
    g0, g = rasterize(plan), rasterize(out)
    rows = range(*g.world_to_cell(np.array([[0, 5.3], [0, 6.8]]))[:, 0])
    c0, c1 = g.world_to_cell(np.array([[3.0, 6], [15.0, 6]]))[:, 1]
    for r in rows:  # every straight line along the corridor was clear and is now cut
        assert not g0.blocks_sight[r, c0:c1].any()
        assert g.blocks_sight[r, c0:c1].any(), r
    labels, _ = ndimage.label(~g.blocks_occupants)
    a, b = g.world_to_cell(np.array([[3.0, 6.0], [15.0, 6.0]]))
    assert labels[tuple(a)] == labels[tuple(b)] != 0


def test_corridor_bend_must_leave_a_passage():
    with pytest.raises(
        PlanError, match=r"elements\[0\]\.depth: must leave 0.6 m of the 2 m corridor free \(<= 1.4, got 1.5\)"
    ):
        apply_element(reference_plan(), TYPES["corridor_bend"], {"at": [9, 6], "width": 2.0, "depth": 1.5})


# ---------------------------------------------------------------------- the contract itself
def _box_type(kind="box", flags=(True, True, True), build=None, params=()):
    def default_build(plan, p):
        return ElementResult(
            obstacles=(
                Obstacle(
                    area=shapely.box(5, 9, 6, 10),
                    blocks_shooter=flags[0],
                    blocks_occupants=flags[1],
                    blocks_sight=flags[2],
                ),
            )
        )

    return ElementType(
        kind=kind,
        description="a box",
        build=build or default_build,
        params=params,
        blocks_shooter=flags[0],
        blocks_occupants=flags[1],
        blocks_sight=flags[2],
    )


def test_contract_breaches_are_plugin_errors():
    plan = reference_plan()
    liar = _box_type(
        build=lambda plan, p: ElementResult(obstacles=(Obstacle(area=shapely.box(5, 9, 6, 10), blocks_sight=False),))
    )
    with pytest.raises(
        PluginError,
        match=r"elements\[0\]: design element 'box' broke the element contract: .*declares \(True, True, True\)",
    ):
        apply_element(plan, liar, {})
    crash = _box_type(build=lambda plan, p: 1 / 0)
    with pytest.raises(PluginError, match=r"elements\[2\]: design element 'box' failed: ZeroDivisionError"):
        apply_element(plan, crash, {}, index=2)
    wrong = _box_type(build=lambda plan, p: [shapely.box(0, 0, 1, 1)])
    with pytest.raises(PluginError, match="not ElementResult"):
        apply_element(plan, wrong, {})
    outside = _box_type(build=lambda plan, p: ElementResult(obstacles=(Obstacle(area=shapely.box(23, 9, 26, 10)),)))
    with pytest.raises(GeometryError, match=r"elements\[0\]: box geometry reaches 2 m2 outside the building"):
        apply_element(plan, outside, {})


def test_check_element_catches_what_the_contract_cannot():
    counter = itertools.count()

    def drifting(plan, p):
        x = 5 + 0.5 * next(counter)
        return ElementResult(obstacles=(Obstacle(area=shapely.box(x, 9, x + 1, 10)),))

    with pytest.raises(ElementCheckError, match="two builds with the same parameters differ"):
        check_element(_box_type(build=drifting), samples=0)
    with pytest.raises(ElementCheckError, match="adds nothing with its defaults"):
        check_element(_box_type(build=lambda plan, p: ElementResult()), samples=0)
    undocumented = _box_type(params=(Param(name="size", default=1.0, min=0.0),))
    with pytest.warns(UserWarning, match="box: parameter 'size' has no doc"):  # optional: a warning, not a failure
        check_element(undocumented)
    liar = _box_type(
        flags=(True, False, False),
        build=lambda plan, p: ElementResult(obstacles=(Obstacle(area=shapely.box(5, 9, 6, 10)),)),
    )
    with pytest.raises(ElementCheckError, match="broke the element contract"):
        check_element(liar, samples=0)


def test_param_coercion_and_messages():
    n = Param(name="n", type=int, default=2, min=1, max=5, doc="count")
    assert n.coerce(3.0) == 3 and isinstance(n.coerce(3.0), int)
    for bad, msg in [(2.5, "must be a whole number"), (True, "must be a whole number"), (9, "must be <= 5 (got 9)")]:
        with pytest.raises(PlanError, match=re_escape(msg)):
            n.coerce(bad)
    line = Param(name="path", type="polyline", doc="line")
    assert line.coerce([[0, 0], [1, 2]]) == ((0.0, 0.0), (1.0, 2.0))
    with pytest.raises(PlanError) as info:
        line.coerce([[0, 0], [1, "x"]])
    assert info.value.where == "path[1]"
    with pytest.raises(AsiDesignError, match=r"default -1.0 must be >= 0"):
        Param(name="bad", default=-1.0, min=0.0)
    assert Param(name="w", default=1.0, min=0, max=3).range_text() == "0 .. 3"


def test_dataclass_parameters():
    @dataclass(frozen=True, kw_only=True)
    class P:
        at: tuple = param(type="point", doc="where")
        size: float = param(1.0, min=0.1, max=3.0, unit="m", doc="edge")

    seen = []

    def build(plan, p):
        seen.append(p)
        x, y = p.at
        return ElementResult(obstacles=(Obstacle(area=shapely.box(x, y, x + p.size, y + p.size)),))

    et = ElementType(kind="square", description="a square", build=build, params=P)
    assert [(p.name, p.type, p.required, p.unit) for p in et.params] == [
        ("at", "point", True, ""),
        ("size", "float", False, "m"),
    ]
    out = apply_element(reference_plan(), et, {"at": [6, 9]})
    assert seen[-1] == P(at=(6.0, 9.0), size=1.0)
    assert out.obstacles[-1].area.area == 1.0
    check_element(et, samples=3)


def re_escape(s: str) -> str:
    import re

    return re.escape(s)


def test_check_element_takes_free_text_from_examples():
    def build(plan, p):
        return ElementResult(obstacles=(Obstacle(area=shapely.box(5, 9, 5 + 0.2 * len(p["label"]), 10)),))

    et = ElementType(
        kind="sign",
        description="a labelled box",
        build=build,
        params=(Param(name="label", type="str", doc="text on the sign"),),
    )
    with pytest.raises(ElementCheckError, match="pass examples="):
        check_element(et)
    check_element(et, examples=[{"label": "EXIT"}], samples=2)
    assert apply_element(reference_plan(), et, {"label": "EXIT"}).obstacles[-1].area.area == pytest.approx(0.8)
