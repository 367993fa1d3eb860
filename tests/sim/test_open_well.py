"""Sight through an open stairwell: the one place it crosses a floor slab (``Stair.open``).

Two storeys 3.5 m apart joined by one stair whose footprint is the well. With the stair open,
the shooter standing in the well on the ground floor sees, along its rays, someone in the well
on the floor above (as far away as the two really are, through the slab's opening), and that
person sees the shooter; with the stair enclosed neither happens, and elsewhere on the floor
nothing changes. Harm never crosses: the harm radius (2.7 m) is below any storey's height.
"""

from __future__ import annotations

import math

import pytest
from shapely.geometry import box

from asi_design.plan.building import Building, Stair, Storey, compose
from asi_design.plan.floorplan import Exit, FloorPlan, Spawn
from asi_design.world.build import build_world
from tests.sim.conftest import STILL, make_sim, run_steps

RISE = 3.5
WELL = box(14, 1, 19, 9)


def _building(open_: bool):
    ground = FloorPlan(
        name="g",
        outline=box(0, 0, 20, 10),
        exits=(Exit(id="main", at=(0, 5), width=2.0, role="main_entrance"),),
        occupant_count=1,
        shooter_spawn=Spawn(center=(16.5, 5.0), size=(1.0, 1.0)),
    )
    upper = FloorPlan(name="1", outline=box(0, 0, 20, 10), occupant_count=2)
    stair = Stair(id="well", storeys=("g", "1"), footprint=WELL, width=1.2, open=open_)
    b = Building(
        name="w", storeys=(Storey(id="g", plan=ground), Storey(id="1", plan=upper, elevation=RISE)), stairs=(stair,)
    )
    return compose(b)


def _sim(open_: bool, **over):
    plan = _building(open_)
    sim = make_sim(build_world(plan), occupants=3, freeze_time=1000.0, ray_radius=0.0, **over)
    dx = plan.levels[1].offset[0]
    return sim, dx


def _rays(sim):
    cfg = sim.config
    return sim.observe()[0][: cfg.n_rays * 5].reshape(cfg.n_rays, 5)


@pytest.mark.parametrize("open_", [True, False])
def test_the_shooter_sees_up_an_open_well_only(open_):
    sim, dx = _sim(open_)
    sim.set_shooter_pose(0, 16.0, 5.0, 0.0)  # in the well, facing east
    sim.set_occupants(0, [(5.0, 5.0), (dx + 17.5, 5.0), (dx + 5.0, 8.0)])  # one below, one in the well above
    ray = _rays(sim)[0]
    if open_:
        # an occupant 1.5 m ahead in plan (its body's 0.25 m radius off), one storey up
        assert ray == pytest.approx([0, 0, 1, 0, (1.5 - 0.25) / 20], abs=1e-5)
    else:
        assert ray[2] == 0 and ray[0] == 1  # the east wall
    # out of the well (the shooter on the open floor) nobody upstairs shows, open or not
    sim.set_shooter_pose(0, 10.0, 5.0, 0.0)
    assert (_rays(sim)[:, 2] == 0).all()


@pytest.mark.parametrize("open_", [True, False])
def test_an_occupant_in_an_open_well_sees_the_shooter_below(open_):
    sim, dx = _sim(open_, awareness=True)
    sim.set_shooter_pose(0, 16.0, 5.0, math.pi)  # in the well on the ground floor
    # upstairs: one in the well (2.5 m across in plan), one on the open floor beyond it
    sim.set_occupants(0, [(2.0, 9.0), (dx + 18.5, 5.0), (dx + 2.0, 9.0)])
    run_steps(sim, STILL, 10)  # 1 s: two of the 0.5 s looks
    cue = sim.occupants(0)["cue"]
    assert cue[1] == ("sight" if open_ else "none") and cue[2] == "none"
    assert (sim.occupants(0)["status"] != "harmed").all()  # 3.5 m up: never within the 2.7 m harm radius
