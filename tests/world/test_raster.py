"""Rasteriser: exact cell counts on hand-built plans, watertight thin walls, exits and obstacles."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy import ndimage
from shapely.geometry import LineString, Polygon

from asi_design.core.errors import PlanError, UnknownNameError
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Obstacle, Spawn, Wall
from asi_design.world.grid import WALL_EXTERIOR, WALL_INTERIOR, WALL_NONE
from asi_design.world.raster import GridFrame, cells_inside, cells_touched, rasterize

EIGHT = np.ones((3, 3), dtype=bool)


def box_plan(**kw) -> FloorPlan:
    base = dict(
        name="box",
        outline=shapely.box(0, 0, 20, 10),
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0),),
        shooter_spawn=Spawn(center=(3, 5)),
    )
    base.update(kw)
    return FloorPlan(**base)


# ---------------------------------------------------------------------- exact counts
def test_small_plan_cell_counts_match_hand_computation(small_plan):
    g = rasterize(small_plan, cell=0.25)
    # Bounds 20 x 10 m plus a one-cell margin each side.
    assert g.shape == (42, 82) and g.origin == (-0.25, -0.25)
    # Floor: centres inside the inner face (0.3 .. 19.7, 0.3 .. 9.7) whose cells the face does
    # not cross: x 0.5 .. 19.5 (76 columns), y 0.5 .. 9.5 (36 rows).
    assert g.inside.sum() == 78 * 38  # centre-in only: 0.375 .. 19.625
    assert (g.wall_kind == WALL_EXTERIOR).sum() == 42 * 82 - 76 * 36
    # Interior wall x 9.925 .. 10.075 touches columns [9.75, 10) and [10, 10.25) on 36 floor rows;
    # the 1.0 m door (y 4.5 .. 5.5) reopens 4 rows.
    assert (g.wall_kind == WALL_INTERIOR).sum() == 2 * 36 - 2 * 4
    col = int(g.world_to_cell(np.array([10.1, 5.0]))[1])
    door_rows = np.flatnonzero(~g.blocks_occupants[:, col] & g.inside[:, col])
    assert len(door_rows) == 4 and g.cell_to_world(np.array([door_rows[0], col]))[1] == pytest.approx(4.625)
    # Entrance 2.0 m x two band rows; exit-1 1.0 m x two band rows.
    assert (g.exit_id == 0).sum() == 8 * 2 and (g.exit_id == 1).sum() == 4 * 2
    assert g.exit_names == ("entrance", "exit-1") and g.exit_is_entrance == (True, False)
    # Hiding place 12..16 x 6..9 by centre: 16 x 12 cells; spawn 4 x 4 m: 16 x 16.
    assert (g.hiding_id == 0).sum() == 16 * 12
    assert g.spawn.sum() == 16 * 16
    assert g.hiding_capacity == (5,) and g.hiding_protected == (False,)
    assert np.isinf(g.lock_time).all()


def test_layer_semantics_for_exits_and_outside(small_plan):
    g = rasterize(small_plan)
    ex = g.exit_id >= 0
    assert not g.blocks_occupants[ex].any()  # reaching one evacuates
    assert g.blocks_shooter[ex].all() and (g.wall_kind[ex] == WALL_EXTERIOR).all()
    outside = (g.wall_kind == WALL_EXTERIOR) & ~ex
    assert g.blocks_shooter[outside].all() and g.blocks_occupants[outside].all() and g.blocks_sight[outside].all()
    # Corner cell (0, 0) lies outside the building.
    assert g.wall_kind[0, 0] == WALL_EXTERIOR and g.blocks_occupants[0, 0]


def test_cell_tests_are_exact_for_boxes():
    frame = GridFrame((0.0, 0.0), 0.5, (10, 10))
    # Edges on grid lines: the box covers exactly 2 x 3 cells, touched or by centre.
    b = shapely.box(1.0, 1.0, 2.0, 2.5)
    assert cells_inside(b, frame).sum() == 6 and cells_touched(b, frame).sum() == 6
    # A sliver inside one cell has no centre but is touched.
    s = shapely.box(1.05, 1.05, 1.1, 1.45)
    assert cells_inside(s, frame).sum() == 0 and cells_touched(s, frame).sum() == 1
    # A courtyard (hole) is excluded by even-odd filling.
    ring = Polygon(shapely.box(0, 0, 5, 5).exterior.coords, [shapely.box(1, 1, 4, 4).exterior.coords])
    assert cells_inside(ring, frame).sum() == 100 - 36


def test_courtyard_cells_are_exterior():
    outline = Polygon(shapely.box(0, 0, 30, 30).exterior.coords, [shapely.box(10, 10, 20, 20).exterior.coords])
    g = rasterize(box_plan(outline=outline, exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0),)))
    r, c = g.world_to_cell(np.array([15.0, 15.0]))
    assert g.wall_kind[r, c] == WALL_EXTERIOR and g.blocks_occupants[r, c]
    r, c = g.world_to_cell(np.array([5.0, 15.0]))
    assert g.wall_kind[r, c] == WALL_NONE and not g.blocks_occupants[r, c]


# ---------------------------------------------------------------------- watertight walls
def _split_plan(angle_deg: float, offset: float, thickness: float) -> FloorPlan:
    """A 20 x 20 room cut in two by one straight wall through (10 + offset, 10) at ``angle_deg``."""
    a = math.radians(angle_deg)
    cx, cy = 10.0 + offset, 10.0 + offset / 3
    d = np.array([math.cos(a), math.sin(a)]) * 40
    path = ((cx - d[0], cy - d[1]), (cx + d[0], cy + d[1]))
    return box_plan(
        outline=shapely.box(0, 0, 20, 20),
        walls=(Wall(path=path, thickness=thickness),),
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 1), width=1.0),),
        shooter_spawn=None,
    )


@pytest.mark.parametrize("cell", [0.25, 0.5])
@pytest.mark.parametrize("angle", [0.0, 7.0, 22.5, 30.0, 45.0, 53.13, 60.0, 81.0, 90.0, 135.0])
def test_thin_wall_never_leaks(angle, cell):
    for offset in (0.0, 0.0371, 0.125, 0.2):
        plan = _split_plan(angle, offset, 0.1)
        g = rasterize(plan, cell=cell)
        a = math.radians(angle)
        n = np.array([-math.sin(a), math.cos(a)])
        cx, cy = 10.0 + offset, 10.0 + offset / 3
        p, q = np.array([cx, cy]) + 3 * n, np.array([cx, cy]) - 3 * n
        for free in (~g.blocks_occupants & g.inside, ~g.blocks_shooter, ~g.blocks_sight):
            # Plain 8-connected flood fill (corner cutting allowed) still never crosses.
            lab, _ = ndimage.label(free, structure=EIGHT)
            (rp, cp), (rq, cq) = g.world_to_cell(p), g.world_to_cell(q)
            assert lab[rp, cp] > 0 and lab[rq, cq] > 0
            assert lab[rp, cp] != lab[rq, cq], (angle, offset, cell)


def test_walls_meeting_corner_to_corner_are_closed():
    # Two wall pieces touching only at the grid corner (10, 10): their cells meet diagonally,
    # which an 8-connected flood (or a ray through the corner) would slip through.
    plan = box_plan(
        outline=shapely.box(0, 0, 20, 20),
        walls=(Wall(area=shapely.box(0, 9.5, 10, 10)), Wall(area=shapely.box(10, 10, 20, 10.5))),
    )
    g = rasterize(plan, cell=0.5)
    (r1, c1), (r2, c2) = g.world_to_cell(np.array([5.0, 5.0])), g.world_to_cell(np.array([5.0, 15.0]))
    for free in (~g.blocks_sight, ~g.blocks_shooter, ~g.blocks_occupants & g.inside):
        lab, _ = ndimage.label(free, structure=EIGHT)
        assert lab[r1, c1] != lab[r2, c2]
    assert (
        g.wall_kind == WALL_INTERIOR
    ).sum() == 2 * 19 + 1  # 19 cells per piece inside, plus the one closing the corner


def test_narrow_door_stays_open_at_coarse_cells():
    plan = box_plan(walls=(Wall(path=((10, 0), (10, 10))),), doors=(Door(at=(10, 5.1), width=0.8),))
    g = rasterize(plan, cell=0.5)
    lab, _ = ndimage.label(~g.blocks_occupants & g.inside)
    (r1, c1), (r2, c2) = g.world_to_cell(np.array([5.0, 5.0])), g.world_to_cell(np.array([15.0, 5.0]))
    assert lab[r1, c1] == lab[r2, c2] > 0
    # Without the door the same wall separates the rooms.
    g2 = rasterize(plan.replace(doors=()), cell=0.5)
    lab2, _ = ndimage.label(~g2.blocks_occupants & g2.inside, structure=EIGHT)
    assert lab2[r1, c1] != lab2[r2, c2]


# ---------------------------------------------------------------------- exits
def test_blocked_exit_becomes_wall(small_plan):
    open_ = rasterize(small_plan)
    g = rasterize(small_plan, blocked_exits=["exit-1"])
    assert g.exit_names == ("entrance",) and g.blocked_exits == ("exit-1",)
    cells = open_.exit_id == 1
    assert cells.sum() == 8
    assert (g.exit_id[cells] == -1).all() and g.blocks_occupants[cells].all()
    assert (g.wall_kind[cells] == WALL_EXTERIOR).all()


def test_unknown_blocked_exit_suggests(small_plan):
    with pytest.raises(UnknownNameError, match=r"did you mean 'exit-1'"):
        rasterize(small_plan, blocked_exits=["exit1"])


def test_entrance_cannot_be_blocked(small_plan):
    with pytest.raises(PlanError, match="main entrance 'entrance' cannot be blocked"):
        rasterize(small_plan, blocked_exits=["entrance"])


# ---------------------------------------------------------------------- obstacles
def test_obstacle_flags_and_lock_time(small_plan):
    glass = Obstacle(area=shapely.box(4, 1, 6, 1.1), blocks_sight=False, kind="glass")
    desk = Obstacle(area=shapely.box(4, 8, 5, 9), blocks_shooter=False, blocks_sight=False)
    lock = Obstacle(
        area=shapely.box(9.9, 4.5, 10.1, 5.5),
        blocks_occupants=False,
        blocks_sight=False,
        active_after=30.0,
        kind="locked_door",
    )
    g = rasterize(small_plan.replace(obstacles=(glass, desk, lock)))
    gl = cells_touched(glass.area, GridFrame(g.origin, g.cell, g.shape))
    assert gl.sum() == 8 * 1  # 2 m x 0.1 m inside one row of cells (1.0 .. 1.25)
    assert g.blocks_shooter[gl].all() and g.blocks_occupants[gl].all() and not g.blocks_sight[gl].any()
    assert (g.wall_kind[gl] == WALL_INTERIOR).all()
    dk = cells_touched(desk.area, GridFrame(g.origin, g.cell, g.shape))
    assert g.blocks_occupants[dk].all() and not g.blocks_shooter[dk].any() and (g.wall_kind[dk] == WALL_NONE).all()
    lk = np.isfinite(g.lock_time)
    assert lk.sum() > 0 and np.all(g.lock_time[lk] == 30.0)
    assert not g.blocks_shooter[lk].any() and not g.blocks_occupants[lk].any()  # the door is open until it locks
    assert g.lock_time.dtype == np.float32


def test_hiding_place_and_spawn_only_on_free_cells(small_plan):
    hp = HidingPlace(id="h", area=shapely.box(9, 6, 11, 9))  # straddles the interior wall
    g = rasterize(small_plan.replace(hiding_places=(hp,)))
    assert not g.blocks_occupants[g.hiding_id >= 0].any()
    assert (g.hiding_id == 0).sum() == (8 - 2) * 12
    assert not g.blocks_shooter[g.spawn].any()


def test_supercover_marks_cells_along_a_diagonal_line():
    frame = GridFrame((0.0, 0.0), 1.0, (10, 10))
    thin = LineString([(0.5, 0.5), (9.5, 6.5)]).buffer(1e-4, cap_style="flat")
    t = cells_touched(thin, frame)
    _lab, n = ndimage.label(t)  # 4-connected
    assert n == 1 and t.sum() >= 9 + 6


def test_geometry_far_outside_the_outline_is_clipped_not_overflowed(small_plan):
    """An obstacle or a door 1e20 m away (a typo in a file) is a warning, and draws nothing."""
    import shapely as _shapely

    from asi_design.plan.floorplan import Door as _Door
    from asi_design.plan.floorplan import Obstacle as _Obstacle
    from asi_design.world.raster import rasterize as _rasterize

    far = small_plan.replace(
        obstacles=(_Obstacle(area=_shapely.box(1e20, 0, 1e20 + 1, 1)),),
        doors=small_plan.doors + (_Door(at=(1e20, 5), width=1.0),),
    )
    g, ref = _rasterize(far), _rasterize(small_plan)
    assert g.shape == ref.shape
    assert (g.blocks_occupants == ref.blocks_occupants).all() and (g.blocks_shooter == ref.blocks_shooter).all()
