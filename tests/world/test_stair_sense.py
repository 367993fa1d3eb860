"""The shooter's sense of the stairs: walking distance to the nearest way up and down, and its storey."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.plan.building import compose
from asi_design.world.build import build_world
from asi_design.world.stair_sense import stair_sense
from tests._buildings import three_storeys


@pytest.fixture(scope="module")
def sense():
    grid, _nav = build_world(compose(three_storeys(width=1.8)))
    return grid, stair_sense(grid)


def test_a_plan_of_one_storey_has_no_stair_sense(small_plan):
    assert stair_sense(build_world(small_plan)[0]) is None


def test_the_top_storey_has_no_way_up_and_the_ground_floor_no_way_down(sense):
    grid, s = sense
    lv = grid.level_id
    assert np.isfinite(s.up[lv == 0]).mean() > 0.9 and np.isfinite(s.down[lv == 2]).mean() > 0.9
    assert not np.isfinite(s.up[lv == 2]).any() and not np.isfinite(s.down[lv == 0]).any()
    # the middle storey has both, and the fields are 0 on the mouths: storey cells linked to a flight
    assert np.isfinite(s.up[lv == 1]).mean() > 0.9 and np.isfinite(s.down[lv == 1]).mean() > 0.9
    mouths = (grid.link >= 0) & (lv >= 0)
    assert (np.minimum(s.up, s.down)[mouths] == 0).all()


def test_distances_are_walking_distances_through_the_enclosure_door(sense):
    grid, s = sense
    # the middle of storey 0's open floor (x 15 m): the enclosures' mouths lie about 11-14 m away as
    # the crow flies, through a door at x 4 or 26 m; the walk is at least the straight line
    r, c = grid.world_to_cell(np.array([[15.0, 10.0]]))[0]
    d = float(s.up[r, c])
    straight = np.hypot(15.0 - 4.0, 0.0)
    assert straight <= d < straight + 10.0
    # farther from the stairs is farther to walk: the field grows from the door inward
    r2, c2 = grid.world_to_cell(np.array([[8.0, 10.0]]))[0]
    assert s.up[r2, c2] < d


def test_on_a_flight_the_way_up_is_its_upper_end_and_the_way_down_its_lower(sense):
    grid, s = sense
    f = grid.flight_id
    for k in range(len(grid.flight_names)):
        on = f == k
        ends = grid.flight_end
        lower, upper = on & (ends == 2 * k) & (grid.link >= 0), on & (ends == 2 * k + 1) & (grid.link >= 0)
        assert (s.up[upper] == 0).all() and (s.down[lower] == 0).all()
        assert (s.up[lower] > 0).all() and (s.down[upper] > 0).all()
        # walking along the flight, the way up comes nearer as the way down goes away
        rows, cols = np.nonzero(on & np.isfinite(s.up) & np.isfinite(s.down))
        total = s.up[rows, cols] + s.down[rows, cols]
        assert np.ptp(total) < 3.0  # a corridor: up + down is about its length everywhere


def test_the_storey_fraction_climbs_from_0_to_1_with_flights_between(sense):
    grid, s = sense
    for k, want in enumerate((0.0, 0.5, 1.0)):
        assert np.allclose(s.storey[grid.level_id == k], want)
    west01 = grid.flight_names.index("west:0-1")
    assert np.allclose(s.storey[grid.flight_id == west01], 0.25)
