"""Harm by room as a report section: which rooms and corridors the harm of a design's runs fell in.

The heat map shows where people were harmed; a designer changes rooms, so the evaluate report
also lists the building graph's rooms and corridor segments (the names the exit-catchment figure
writes on the plan) with their floor, the occupants who stood there at the start and the harm
in them (:mod:`asi_design.runs.rooms` works the numbers out: analysis does not read the world).
A room with many people at the start and little harm is one the design protects; the reverse
is where to look.
"""

from __future__ import annotations

from collections.abc import Sequence

from asi_design.analysis.document import Doc
from asi_design.runs.rooms import RoomRow, RoomTable, room_table
from asi_design.runs.variant import Variant
from asi_design.sim.records import EpisodeRecord

__all__ = ["ROOM_HEADERS", "room_rows", "room_section"]

ROOM_HEADERS = ("room", "area, m2", "occupants at start (per run)", "harmed per run", "share of harm")
_MOST = 15  # rows before the rest are summed in one line: the table is for the rooms that matter


def room_section(doc: Doc, v: Variant, records: Sequence[EpisodeRecord], *, most: int = _MOST) -> RoomTable:
    """Add the "Harm by room" section for ``v``'s ``records``; returns the table it was made from."""
    table = room_table(v, records)
    doc.h("Harm by room")
    rows, rest = _shown(table, most)
    doc.p(
        f"Rooms and corridor segments of the building graph (named as on the exit-catchment figure), most "
        f"harmed first; {table.harmed} occupants were harmed over {table.runs} runs. " + _starts_sentence(table)
    )
    doc.table(list(ROOM_HEADERS), room_rows(rows + ([table.elsewhere] if table.elsewhere else [])))
    if rest:
        doc.p(_rest_sentence(rest, table.runs))
    return table


def room_rows(rows: Sequence[RoomRow]) -> list[list[str]]:
    """Table cells: name, area, occupants at start, harmed per run and share of harm (percent)."""
    return [
        [
            r.name,
            f"{r.area_m2:.0f}",
            "–" if r.start_per_run is None else f"{r.start_per_run:.2f}",
            f"{r.harmed_per_run:.2f}",
            f"{100 * r.harm_share:.1f} %",
        ]
        for r in rows
    ]


def _shown(table: RoomTable, most: int) -> tuple[list[RoomRow], list[RoomRow]]:
    """The rows the table lists (the most harmed, at most ``most``) and those it sums in a line.

    Rooms no occupant was harmed in nor stood in at the start say nothing, so they go to the line
    even when fewer than ``most`` rooms were harmed; a plan of few rooms keeps all of them.
    """
    rows = list(table.rows)
    if len(rows) <= most:
        return rows, []
    keep = [r for r in rows[:most] if r.harmed_per_run > 0 or (r.start_per_run or 0.0) > 0]
    return keep, rows[len(keep) :]


def _starts_sentence(table: RoomTable) -> str:
    if not table.starts_exact:
        return (
            "Occupants at start are left out (–): the simulator no longer places these runs' occupants as "
            "their records say (the runs come from another version)."
        )
    return (
        "Occupants at start: those standing in the room when the incident began, the mean per run, exact "
        "(the simulator's own placement, uniform over the floor, redrawn from each run's episode key). "
        "Share of harm: the room's part of all the harm over the runs."
    )


def _rest_sentence(rest: Sequence[RoomRow], runs: int) -> str:
    harmed = sum(r.harmed_per_run for r in rest)
    share = 100 * sum(r.harm_share for r in rest)
    what = f"{len(rest)} more rooms and corridor segments"
    if harmed == 0:
        return f"{what}: nobody harmed in any of them."
    return f"{what}: {harmed:.2f} harmed per run between them ({share:.1f} % of the harm), at most " + (
        f"{max(r.harmed_per_run for r in rest):.2f} per run in any one (over {runs} runs)."
    )
