"""Harm by room: every harm and every start in exactly one row, the starts the simulator's own."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from asi_design.analysis.document import Doc
from asi_design.analysis.room_section import ROOM_HEADERS, room_section
from asi_design.runs.rooms import room_labels, room_table
from asi_design.runs.variant import make_variant
from asi_design.shooters import get_shooter
from asi_design.sim import run_episodes
from asi_design.world.build import build_world
from asi_design.world.building import label_nodes

RUNS = 8


@pytest.fixture(scope="module")
def ran():
    from tests.conftest import build_small_plan

    v = make_variant(build_small_plan(), name="small", shooter="greedy")
    world = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    records = run_episodes(world, get_shooter("greedy"), n_runs=RUNS, seed=5, config=v.sim, trajectories=RUNS)
    return v, world, records


def _all_rows(table):
    return list(table.rows) + ([table.elsewhere] if table.elsewhere else [])


def test_every_harm_and_every_start_is_in_one_row(ran):
    v, (grid, _nav), records = ran
    table = room_table(v, records)
    rows = _all_rows(table)
    harmed = sum(r.harmed for r in records)
    assert harmed > 0  # the greedy shooter harms someone in the small box, or the test says nothing
    assert table.runs == RUNS and table.harmed == harmed
    assert sum(r.harmed_per_run for r in rows) * RUNS == pytest.approx(harmed)
    assert sum(r.harm_share for r in rows) == pytest.approx(1.0)
    assert table.starts_exact
    assert sum(r.start_per_run for r in rows) * RUNS == pytest.approx(sum(r.occupants for r in records))
    # most harmed first; the graph's rooms and corridors, each once, with the graph's floor areas
    per_run = [r.harmed_per_run for r in table.rows]
    assert per_run == sorted(per_run, reverse=True)
    nodes = label_nodes(grid)
    rooms = {n: float(a) for n, k, a in zip(nodes.names, nodes.kinds, nodes.area) if k in ("room", "corridor")}
    assert sorted(r.name for r in table.rows) == sorted(rooms)
    assert all(r.area_m2 == pytest.approx(rooms[r.name], abs=0.01) for r in table.rows)
    # the small box: 20 x 10 m less its walls and the 12 m2 hiding place
    assert 150 < sum(r.area_m2 for r in table.rows) < 188


def test_starts_and_harm_per_room_match_the_recorded_positions(ran):
    # the occupants' recorded first frame is where they started: count it per node by hand
    v, (grid, _nav), records = ran
    table = room_table(v, records)
    nodes = label_nodes(grid)
    start = np.zeros(nodes.n, int)
    harm = np.zeros(nodes.n, int)
    for r in records:
        tr = r.occupant_trajectory
        assert tr is not None and tr.occupants == r.occupants
        rc = grid.world_to_cell(np.column_stack([tr.x[0], tr.y[0]]))
        np.add.at(start, nodes.node_id[rc[:, 0], rc[:, 1]], 1)
        if r.harm_positions:
            rc = grid.world_to_cell(np.asarray(r.harm_positions))
            np.add.at(harm, nodes.node_id[rc[:, 0], rc[:, 1]], 1)
    assert start.sum() == sum(r.occupants for r in records)
    for row in table.rows:
        k = nodes.names.index(row.name)
        assert row.start_per_run * RUNS == pytest.approx(start[k]), row.name
        assert row.harmed_per_run * RUNS == pytest.approx(harm[k]), row.name


def test_starts_of_later_runs_and_other_seeds_are_reproduced_too(ran):
    v, world, _ = ran
    a = run_episodes(world, get_shooter("greedy"), n_runs=3, seed=11, first_run=40, config=v.sim, trajectories=43)
    b = run_episodes(world, get_shooter("greedy"), n_runs=2, seed=2, first_run=7, config=v.sim, trajectories=9)
    records = a + b
    table = room_table(v, records)
    assert table.starts_exact
    grid = world[0]
    nodes = label_nodes(grid)
    start = np.zeros(nodes.n + 1, int)
    for r in records:
        rc = grid.world_to_cell(np.column_stack([r.occupant_trajectory.x[0], r.occupant_trajectory.y[0]]))
        np.add.at(start, nodes.node_id[rc[:, 0], rc[:, 1]], 1)
    for row in table.rows:
        assert row.start_per_run * len(records) == pytest.approx(start[nodes.names.index(row.name)])


def test_records_the_simulator_cannot_reproduce_leave_the_starts_out(ran):
    v, _, records = ran
    other = [dataclasses.replace(records[0], episode_key=records[0].episode_key ^ 1), *records[1:]]
    table = room_table(v, other)
    assert not table.starts_exact and all(r.start_per_run is None for r in _all_rows(table))
    assert table.harmed == sum(r.harmed for r in records)  # the harm does not need the starts
    doc = Doc(title="t")
    room_section(doc, v, other)
    assert "left out (–)" in doc.markdown()


def test_no_records_no_harm(ran):
    v, _, _ = ran
    table = room_table(v, [])
    assert table.runs == 0 and table.harmed == 0 and table.elsewhere is None
    assert all(r.harmed_per_run == 0 and r.harm_share == 0 for r in table.rows)


def test_the_section_lists_the_most_harmed_and_sums_the_rest(ran):
    v, _, records = ran
    doc = Doc(title="t")
    table = room_section(doc, v, records, most=1)
    md = doc.markdown()
    assert "## Harm by room" in md and "| " + " | ".join(ROOM_HEADERS) + " |" in md
    top = table.rows[0]
    assert f"| {top.name} | {top.area_m2:.0f} | {top.start_per_run:.2f} | {top.harmed_per_run:.2f} |" in md
    body = md.split("## Harm by room")[1]
    listed = [line for line in body.splitlines() if line.startswith("| ") and not line.startswith("| room |")]
    assert len(listed) == 1 + (table.elsewhere is not None)
    assert f"{len(table.rows) - 1} more rooms and corridor segments" in md


def test_labels_name_rooms_at_a_point_inside_them_and_the_figure_writes_them(ran):
    from asi_design.drawing.figures import exit_catchments as catchment_figure
    from asi_design.runs.catchment import exit_catchments

    v, (grid, _nav), _ = ran
    nodes = label_nodes(grid)
    labels = room_labels(v)
    assert labels and all(nodes.kinds[nodes.names.index(n)] in ("room", "corridor") for n, _x, _y in labels)
    for name, x, y in labels:
        r, c = grid.world_to_cell(np.array([x, y]))
        assert nodes.node_id[r, c] == nodes.names.index(name)
    assert room_labels(v, min_m2=1e9) == ()
    c = exit_catchments(v)
    ax = catchment_figure(v.plan, c.image, c.extent, c.exits, labels=labels).axes[0]
    texts = {t.get_text(): t for t in ax.texts}
    assert {n for n, _x, _y in labels} <= set(texts)
    assert texts[labels[0][0]].get_fontsize() >= 6.5 and texts[labels[0][0]].get_path_effects()
    # a label on top of another is left out: the first (the larger room) keeps its place
    name, x, y = labels[0]
    crowded = [(name, x, y), ("on top", x + 0.1, y)]
    ax = catchment_figure(v.plan, c.image, c.extent, c.exits, labels=crowded).axes[0]
    assert name in {t.get_text() for t in ax.texts} and "on top" not in {t.get_text() for t in ax.texts}
