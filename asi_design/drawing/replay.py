"""The replay: runs animated in report.html as SVG, from a JSON scene embedded in the page.

A report shows a few runs play out: the plan (walls, exits, blocked exits, hiding places,
obstacles, the shooter's spawn), the shooter walking with its path so far, each harm appearing
where and when it happened, and, where a run recorded them, every occupant coloured by state.
A time slider, play and pause, the speed and the run are the controls. The page stays
self-contained: the scene is a ``<script type="application/json" id="asi-replay-data">``
block and the player is plain JavaScript (``replay.js`` beside this module) drawing SVG, with
nothing fetched.

The scene's format (``docs/usage.md``, "The replay and its data") has a slot for occupants'
frames, ``{"states": [names], "tracks": [{"id", "t", "x", "y", "state"}]}`` per run, filled by
:func:`occupant_block` from arrays of positions and states per frame, or from a run's recorded
:class:`~asi_design.sim.records.OccupantTrajectory` by :func:`trajectory_occupants` (each
track thinned to the vertices that keep it within 5 cm, every change of state kept); a run
without it shows the shooter and the harms only. The runs played back are picked over all of a
variant's runs (:func:`~asi_design.sim.records.representative_runs`); the reports re-simulate
those so they carry occupants whatever ``--trajectories`` says (:mod:`asi_design.runs.replays`).

The colours are the palette's (:data:`~asi_design.drawing.palette.COLOURS`, in the scene's
``palette``): the player has none of its own. What a design changes is in the scene too
(``changes`` of each plan, drawn in the accent), with the rooms' names, the incident's marks
(first harm, alarm, responders) for the time line, and each exit's evacuees counted as they leave.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from importlib import resources
from typing import Any

import numpy as np
from shapely.geometry.base import BaseGeometry

from asi_design.drawing.changes import Change, element_changes, plan_changes
from asi_design.drawing.palette import ACCENT, ACCENT_LABEL, COLOURS, VARIANT_COLOURS
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.geometry import simplify_track
from asi_design.sim.records import EpisodeRecord, OccupantTrajectory, representative_runs

__all__ = [
    "REPLAY_CSS",
    "REPLAY_FORMAT",
    "REPLAY_STATES",
    "occupant_block",
    "plan_scene",
    "replay_html",
    "replay_scene",
    "representative_runs",
    "run_scene",
    "trajectory_occupants",
]

REPLAY_FORMAT = 1
_DIGITS = 2  # centimetres: the grid is 25 cm, nobody needs more
_TOLERANCE = 0.05  # m a thinned shooter path may stray from the sampled one (simplify_track)
#: The states a recorded occupant is drawn in: the kernel's codes (OCCUPANT_STATES), with "in the
#: building" split into waiting (not moved from the start yet) and walking.
REPLAY_STATES = ("waiting", "walking", "sheltered", "harmed", "evacuated")
_BY_CODE = np.array([1, 2, 4, 3, 3])  # OCCUPANT_STATES code -> REPLAY_STATES index (0 split below)


def _r(v: float) -> float:
    return round(float(v), _DIGITS)


def _polygons(g: BaseGeometry | None) -> list[list[list[list[float]]]]:
    """Every polygon of ``g`` as rings of ``[x, y]`` (exterior first), rounded to centimetres."""
    if g is None or g.is_empty:
        return []
    if g.geom_type == "Polygon":
        rings = [g.exterior, *g.interiors]
        return [[[[_r(x), _r(y)] for x, y in ring.coords[:-1]] for ring in rings]]
    return [p for part in getattr(g, "geoms", []) for p in _polygons(part)]


def plan_scene(
    plan: FloorPlan,
    blocked: Sequence[str] = (),
    *,
    changes: Sequence[Change] = (),
    rooms: Sequence[tuple[str, float, float]] = (),
) -> dict[str, Any]:
    """The still part of a replay: floor, walls (doors and exits cut), exits, hiding places, obstacles,
    spawn, what the design changes (``changes``, drawn in the accent) and room names (``rooms``:
    name, x, y in metres)."""
    plan = apply_elements(plan)
    walls = plan.exterior_walls.union(plan.interior_walls)
    exits = []
    for e in plan.exits:
        box = plan.exit_opening(e).intersection(plan.exterior_wall_solid)
        exits.append(
            {
                "id": e.id,
                "role": e.role,
                "at": [_r(e.at[0]), _r(e.at[1])],
                "width": e.width,
                "blocked": e.id in blocked,
                "polygons": _polygons(box if not box.is_empty else plan.exit_opening(e)),
            }
        )
    return {
        "name": plan.name,
        "floor": _polygons(plan.outline),
        "walls": _polygons(walls),
        "exits": exits,
        "hiding": [{"id": h.id, "capacity": h.capacity, "polygons": _polygons(h.area)} for h in plan.hiding_places],
        "obstacles": [{"kind": o.kind, "polygons": _polygons(o.area)} for o in plan.obstacles],
        "spawn": _polygons(plan.shooter_spawn.polygon) if plan.shooter_spawn is not None else None,
        "changes": [{"label": c.label, "polygons": _polygons(c.geometry.buffer(0.2))} for c in changes],
        "rooms": [{"name": n, "at": [_r(x), _r(y)]} for n, x, y in rooms],
    }


def occupant_block(
    t: Sequence[float],
    x: np.ndarray,
    y: np.ndarray,
    state: np.ndarray,
    states: Sequence[str],
    keep: Sequence[np.ndarray] | None = None,
) -> dict[str, Any]:
    """The replay's occupant slot from frames: ``x``, ``y``, ``state`` shaped ``(frames, occupants)``.

    ``state[k, j]`` indexes ``states`` (names such as ``walking``, ``frozen``, ``sheltered``,
    ``evacuated``, ``harmed``; the page colours the known ones and draws evacuated occupants no
    more). Each occupant becomes a track of parallel lists ``t, x, y, state``; frames where its
    position is not finite are left out, and with ``keep`` (frame indices per occupant) so is
    every frame not listed.
    """
    t = np.asarray(t, float)
    x, y, state = np.asarray(x, float), np.asarray(y, float), np.asarray(state, int)
    tracks = []
    for j in range(x.shape[1] if x.ndim == 2 else 0):
        ok = np.isfinite(x[:, j]) & np.isfinite(y[:, j])
        if keep is not None:
            listed = np.zeros(len(t), bool)
            listed[np.asarray(keep[j], int)] = True
            ok &= listed
        tracks.append(
            {
                "id": j,
                "t": [_r(v) for v in t[ok]],
                "x": [_r(v) for v in x[ok, j]],
                "y": [_r(v) for v in y[ok, j]],
                "state": [int(s) for s in state[ok, j]],
            }
        )
    return {"states": list(states), "tracks": tracks}


def trajectory_occupants(traj: OccupantTrajectory, *, tolerance: float = _TOLERANCE) -> dict[str, Any]:
    """The replay's occupant slot of a recorded run, in :data:`REPLAY_STATES`.

    An occupant in the building is ``waiting`` until its position first differs from its start,
    ``walking`` from then on. Each track ends at the first frame of its final state (evacuated,
    harmed, sheltered: the page holds it there) and is thinned as the shooter's path is
    (:func:`~asi_design.plan.geometry.simplify_track`), keeping the frames where the state changes,
    so the drawing matches the recorded frames within ``tolerance`` metres and states exactly.
    """
    x = np.asarray(traj.x, float)
    y = np.asarray(traj.y, float)
    code = np.asarray(traj.state, int)
    frames, n = code.shape
    if frames == 0:
        return {"states": list(REPLAY_STATES), "tracks": []}
    t = np.arange(frames) * float(traj.frame_dt)
    moved = np.logical_or.accumulate((x != x[:1]) | (y != y[:1]), axis=0)
    state = np.where(code == 0, np.where(moved, 1, 0), _BY_CODE[np.clip(code, 0, 4)])
    keep = []
    for j in range(n):
        other = np.flatnonzero(state[:, j] != state[-1, j])
        last = frames - 1 if state[-1, j] <= 1 else int(other[-1]) + 1 if len(other) else 0
        k = simplify_track(np.column_stack([x[: last + 1, j], y[: last + 1, j]]), t[: last + 1], tolerance=tolerance)
        change = np.flatnonzero(np.diff(state[: last + 1, j]) != 0)
        keep.append(np.union1d(k, np.concatenate([change, change + 1])).astype(int))
    return occupant_block(t, x, y, state, REPLAY_STATES, keep)


def run_scene(
    record: EpisodeRecord, *, variant: str, label: str, occupants: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """One run of the replay: the shooter's path thinned with its times, harms, evacuations, counts, and
    its occupants (``occupants``, else the record's ``occupant_trajectory`` when it has one)."""
    path = np.asarray(record.shooter_trajectory, float).reshape(-1, 2)
    times = np.arange(len(path)) * float(record.trajectory_dt)
    keep = simplify_track(path, times, tolerance=_TOLERANCE) if len(path) else np.zeros(0, int)
    harms = np.asarray(record.harm_positions, float).reshape(-1, 2)
    ht = list(record.harm_times)[: len(harms)]
    duration = max(float(record.duration), float(times[-1]) if len(times) else 0.0)
    if occupants is None and record.occupant_trajectory is not None:
        occupants = trajectory_occupants(record.occupant_trajectory)
    return {
        "variant": variant,
        "label": label,
        "run_index": int(record.run_index),
        "seed": int(record.episode_key),
        "duration": round(duration, 1),
        "end_reason": record.end_reason,
        "occupants_total": int(record.occupants),
        "counts": {
            "evacuated": record.evacuated,
            "harmed": record.harmed,
            "sheltered": record.sheltered,
            "in_building": record.in_building,
        },
        "shooter": {
            "t": [_r(times[k]) for k in keep],
            "x": [_r(path[k, 0]) for k in keep],
            "y": [_r(path[k, 1]) for k in keep],
        },
        "harms": {
            "t": [_r(v) for v in ht],
            "x": [_r(p[0]) for p in harms[: len(ht)]],
            "y": [_r(p[1]) for p in harms[: len(ht)]],
        },
        "evacuations": sorted(_r(v) for v in record.evacuation_times),
        "exits_used": dict(record.exits_used),
        "occupants": dict(occupants) if occupants is not None else None,
    }


def replay_scene(
    panels: Sequence[tuple[str, FloorPlan, Sequence[str], Sequence[EpisodeRecord]]],
    *,
    runs: int = 3,
    same_runs: bool = False,
    rooms: Mapping[str, Sequence[tuple[str, float, float]]] | None = None,
    marks: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """The JSON scene of a report's replay: the plan of every variant and a few runs of each.

    Args:
        panels: ``(variant name, plan, blocked exits, records)`` per variant; the first is the
            baseline the others' changes are drawn against (one variant alone: its own design
            elements are its change).
        runs: how many runs per variant (see :func:`~asi_design.sim.records.representative_runs`),
            picked over all of each variant's records.
        same_runs: show every variant's runs at the first variant's run indices (a paired
            comparison: run i is the same incident in every variant).
        rooms: variant -> room names to write on its plan (name, x, y).
        marks: the time line's marks, label -> seconds (first harm, alarm, responders).
    """
    plans, out = {}, []
    bounds = np.array([p.outline.bounds for _, p, _, _ in panels], float)
    first = list(panels[0][3]) if panels else []
    wanted = [(first[i].run_index, why) for i, why in representative_runs(first, runs)]
    base = panels[0] if panels else None
    for k, (name, plan, blocked, records) in enumerate(panels):
        if k == 0 or base is None:
            changes = element_changes(plan)
        else:
            changes = plan_changes(base[1], plan, base_blocked=base[2], blocked=blocked)
        plans[name] = plan_scene(plan, blocked, changes=changes, rooms=(rooms or {}).get(name, ()))
        if same_runs:
            by_index = {r.run_index: r for r in records}
            picks = [(by_index[i], why) for i, why in wanted if i in by_index]
        else:
            picks = [(records[i], why) for i, why in representative_runs(records, runs)]
        for r, why in picks:
            label = (
                f"{name}: " if len(panels) > 1 else ""
            ) + f"run {r.run_index} ({why}: {r.harmed} harmed, {r.evacuated} evacuated)"
            out.append(run_scene(r, variant=name, label=label))
    b = (
        [float(bounds[:, 0].min()), float(bounds[:, 1].min()), float(bounds[:, 2].max()), float(bounds[:, 3].max())]
        if len(bounds)
        else [0.0, 0.0, 1.0, 1.0]
    )
    return {
        "format": "asi-design-replay",
        "version": REPLAY_FORMAT,
        "units": "m",
        "bounds": [_r(math.floor(b[0])), _r(math.floor(b[1])), _r(math.ceil(b[2])), _r(math.ceil(b[3]))],
        "plans": plans,
        "variants": [p[0] for p in panels],
        "runs": out,
        "marks": [{"label": k, "t": _r(v)} for k, v in (marks or {}).items()],
        "palette": {**COLOURS, "accent": ACCENT, "accent_label": ACCENT_LABEL, "series": list(VARIANT_COLOURS)},
        **_storeys(panels[0][1] if panels else None),
    }


def _storeys(plan: FloorPlan | None) -> dict[str, Any]:
    """A building's storeys for the replay's storey switch: id, name, elevation, sheet bounds."""
    if plan is None or not plan.levels:
        return {}
    return {
        "storeys": [
            {"id": lv.id, "name": lv.name, "elevation": lv.elevation, "bounds": [_r(v) for v in lv.bounds]}
            for lv in plan.levels
        ]
    }


def _player() -> str:
    return resources.files("asi_design.drawing").joinpath("replay.js").read_text(encoding="utf-8")


def replay_html(scene: Mapping[str, Any]) -> str:
    """The replay as an HTML fragment: controls, the SVG, the JSON scene and the player script."""
    data = json.dumps(scene, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    data = data.replace("</", "<\\/")  # the scene can never close its <script> element
    return (
        "<section id='asi-replay' class='replay' aria-label='replay of simulated runs'>"
        "<div class='replay-controls'>"
        "<label>design <select id='replay-variant'></select></label>"
        "<label>run <select id='replay-run'></select></label>"
        "<label>storey <select id='replay-storey'></select></label>"
        "<button id='replay-play' type='button' aria-pressed='false'>Play</button>"
        "<output id='replay-time'>0.0 s</output>"
        "<label>speed <select id='replay-speed'><option value='1'>1\u00d7</option><option value='2'>2\u00d7</option>"
        "<option value='5' selected>5\u00d7</option><option value='10'>10\u00d7</option>"
        "<option value='30'>30\u00d7</option></select></label></div>"
        "<div class='replay-track'><input id='replay-slider' type='range' min='0' max='1' step='0.1' value='0' "
        "aria-label='time in seconds'><div id='replay-marks' class='replay-marks' aria-label='incident marks'></div></div>"
        "<div class='replay-body'>"
        "<svg id='replay-svg' xmlns='http://www.w3.org/2000/svg' role='img' aria-label='floor plan replay'></svg>"
        "<div class='replay-side'><p id='replay-status' class='replay-status'></p>"
        "<p id='replay-legend' class='replay-legend'></p></div></div>"
        "</section>"
        f"<script type='application/json' id='asi-replay-data'>{data}</script>"
        f"<script>{_player()}</script>"
    )


REPLAY_CSS = (
    ".replay{border:1px solid #ddd;border-radius:4px;padding:.6rem;margin:1rem 0;background:#fcfcfc}"
    ".replay-controls{display:flex;gap:.8rem;align-items:center;flex-wrap:wrap;font-size:.9rem}"
    ".replay-track{margin:.4rem 0 0}#replay-slider{width:100%;margin:0;display:block}"
    ".replay-marks{position:relative;height:1.3rem;font-size:.72rem;color:#444}"
    ".replay-marks span{position:absolute;top:0;white-space:nowrap;border-left:2px solid #444;padding-left:.2rem;"
    "line-height:1.2rem}.replay-marks span.end{transform:translateX(-100%);border-left:0;"
    "border-right:2px solid #444;padding:0 .2rem 0 0}"
    ".replay-body{display:grid;grid-template-columns:minmax(0,1fr) 13.5rem;gap:.8rem;align-items:start}"
    "#replay-svg{width:100%;height:auto;max-height:75vh;background:#fff;display:block;margin-top:.3rem}"
    ".replay-side{position:sticky;top:.5rem;font-size:.8rem}"
    ".replay-status{margin:.3rem 0}.replay-legend{color:#444;margin:.3rem 0}"
    ".replay-legend span{display:block;margin:.15rem 0}.replay-legend i{display:inline-block;"
    "width:.8rem;height:.8rem;margin-right:.4rem;vertical-align:middle;border-radius:50%;box-sizing:border-box}"
    ".replay-legend .note{font-style:italic}"
)
