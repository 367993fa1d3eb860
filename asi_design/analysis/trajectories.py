"""Occupants' trajectories out of the run store: PedPy's text format, the walkable area, the replay's runs.

With ``--trajectories N`` the first N runs of each variant keep every occupant's position and
state at each trajectory frame (:class:`~asi_design.sim.records.OccupantTrajectory`, stored by
:meth:`~asi_design.runs.store.RunStore.trajectories`). This module writes them where pedestrian
researchers read trajectories: one whitespace-separated text file per run in the layout of the
Pedestrian Dynamics Data Archive that PedPy's ``load_trajectory_from_txt`` reads (a ``#``
header with ``framerate`` and the unit, then ``id frame x y z`` rows), the plan's walkable
floor as WKT for ``pedpy.WalkableArea``, and a JSON index with the frame rate and what each
file holds. A row is written only while the occupant is in the building and not in a hiding
place (state 0: waiting or walking): PedPy analyses people inside the walkable area, and an
evacuee's last position lies in the exit's opening. Each occupant's rows are consecutive frames
(nobody comes back), ids are the occupant's slot in the run, 0-based.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from asi_design.analysis.summary import VariantRuns
from asi_design.core.files import atomic_folder
from asi_design.core.version import __version__
from asi_design.sim.records import OCCUPANT_STATES, OccupantTrajectory

__all__ = [
    "TRAJECTORY_FOLDER",
    "TRAJECTORY_FORMAT",
    "export_variant",
    "pedpy_rows",
    "storey_rows",
    "with_trajectories",
    "write_trajectories",
]

TRAJECTORY_FORMAT = 1
TRAJECTORY_FOLDER = "trajectories"
_IN_AREA = 0  # the state whose rows PedPy gets: in the building, waiting or walking


def with_trajectories(vr: VariantRuns, store) -> tuple[VariantRuns, dict[int, OccupantTrajectory]]:
    """``vr`` with the stored trajectories attached to its records (``occupant_trajectory``), and them by run."""
    trajs = {k: t for k, t in store.trajectories(vr.name).items() if k in set(vr.run_indices)}
    if not trajs or vr.records is None:
        return vr, trajs
    records = [dataclasses.replace(r, occupant_trajectory=trajs.get(r.run_index)) for r in vr.records]
    return dataclasses.replace(vr, records=records), trajs


def pedpy_rows(t: OccupantTrajectory) -> np.ndarray:
    """``(rows, 4)`` of ``id, frame, x, y`` for every frame an occupant is in the area, sorted by frame then id."""
    frame, occupant = np.nonzero(np.asarray(t.state) == _IN_AREA)
    return np.column_stack(
        [occupant, frame, np.asarray(t.x, float)[frame, occupant], np.asarray(t.y, float)[frame, occupant]]
    )


def storey_rows(t: OccupantTrajectory, level) -> np.ndarray:
    """:func:`pedpy_rows` of the occupants on one storey of a building (a :class:`~asi_design.plan.Level`),
    in the building's own x-y (the sheet's offset taken off); people on a stair flight are on none."""
    rows = pedpy_rows(t)
    x0, y0, x1, y1 = level.bounds
    on = (rows[:, 2] >= x0) & (rows[:, 2] <= x1) & (rows[:, 3] >= y0) & (rows[:, 3] <= y1)
    rows = rows[on].copy()
    rows[:, 2] -= level.offset[0]
    rows[:, 3] -= level.offset[1]
    return rows


def _text(t: OccupantTrajectory, *, plan: str, variant: str, seed: int | None, level=None) -> str:
    rows = pedpy_rows(t) if level is None else storey_rows(t, level)
    z = 0.0 if level is None else float(level.elevation)
    rate = 1.0 / t.frame_dt
    title = " ".join(
        f"asi-design {__version__} occupant trajectories: plan {plan}, variant {variant}, run {t.run_index}".split()
    )  # one line whatever the names hold
    head = [
        f"# {title}"
        + ("" if seed is None else f" (run key {seed})")
        + ("" if level is None else f", storey {level.id}"),
        f"# framerate: {rate:g}",
        "# ID: occupant; FR: frame, FR / rate seconds from the start; Z: floor level",
        "# rows only while the occupant is inside and not in a hiding place",
        "# unit: metres (x/m y/m z/m)",
        "# ID FR X Y Z",
    ]
    body = [f"{int(i)} {int(k)} {x:.3f} {y:.3f} {z:.3f}" for i, k, x, y in rows]
    return "\n".join(head + body) + "\n"


def write_trajectories(
    folder: Path,
    vr: VariantRuns,
    trajectories: Mapping[int, OccupantTrajectory],
    *,
    seeds: Mapping[int, int] | None = None,
) -> Path | None:
    """The PedPy export of one variant's recorded runs in ``folder`` (replaced whole); ``None`` without any.

    Writes ``run_NNNN.txt`` per recorded run, ``walkable_area.wkt`` (the plan's walkable floor:
    inside the exterior walls, off interior walls and blocking obstacles) and
    ``trajectories.json`` (format, frame rate, unit, state codes, and per run its file, key,
    occupants, frames, rows, distinct ids and the outcome states' counts in its last frame). The folder is built beside its place and
    renamed into it, so it is there complete or not at all.
    """
    folder = Path(folder)
    if not trajectories:
        return None
    plan = vr.variant.plan
    walkable = plan.walkable
    rates = {round(1.0 / t.frame_dt, 9) for t in trajectories.values()}
    runs = []
    with atomic_folder(folder) as tmp:
        for k in sorted(trajectories):
            t = trajectories[k]
            name = f"run_{k:04d}.txt"
            seed = None if seeds is None else seeds.get(k)
            (tmp / name).write_text(_text(t, plan=plan.name, variant=vr.name, seed=seed), encoding="utf-8")
            storeys = {}
            for lv in plan.levels:  # a building: PedPy's data are 2-D, so one file per storey too
                sname = f"run_{k:04d}_storey_{lv.id}.txt"
                text = _text(t, plan=plan.name, variant=vr.name, seed=seed, level=lv)
                (tmp / sname).write_text(text, encoding="utf-8")
                storeys[lv.id] = {"file": sname, "rows": int(len(storey_rows(t, lv))), "z_m": lv.elevation}
            rows = pedpy_rows(t)
            runs.append(
                {
                    "run_index": k,
                    "file": name,
                    "seed": seed,
                    "occupants": t.occupants,
                    "frames": t.frames,
                    "duration_s": round((t.frames - 1) * t.frame_dt, 6),
                    "rows": int(len(rows)),
                    "ids": int(len(np.unique(rows[:, 0]))) if len(rows) else 0,
                    "last_frame_counts": t.counts(),
                    **({"storeys": storeys} if storeys else {}),
                }
            )
        (tmp / "walkable_area.wkt").write_text(walkable.wkt + "\n", encoding="utf-8")
        storey_areas = {}
        if plan.levels and plan.building is not None:
            for st in plan.building.storeys:
                wname = f"walkable_area_storey_{st.id}.wkt"
                (tmp / wname).write_text(st.plan.walkable.wkt + "\n", encoding="utf-8")
                storey_areas[st.id] = wname
        index = {
            "format": "asi-design-trajectories",
            "version": TRAJECTORY_FORMAT,
            "asi_design": __version__,
            "plan": plan.name,
            "variant": vr.name,
            "seed": vr.seed,
            "units": "m",
            "frame_rate": rates.pop() if len(rates) == 1 else None,
            "frame_dt_s": trajectories[min(trajectories)].frame_dt,
            "columns": ["id", "frame", "x", "y", "z"],
            "rows_for_state": OCCUPANT_STATES[_IN_AREA],
            "states": list(OCCUPANT_STATES),
            "walkable_area": "walkable_area.wkt",
            "walkable_area_type": walkable.geom_type,
            "walkable_area_m2": round(float(walkable.area), 3),
            "load": "pedpy.load_trajectory_from_txt(trajectory_file=Path('run_0000.txt')); "
            "pedpy.WalkableArea(Path('walkable_area.wkt').read_text())",
            "runs": runs,
            **(
                {
                    "storey_files": "run_NNNN_storey_<id>.txt: that storey's occupants in the building's x-y, z its "
                    "elevation; run_NNNN.txt holds everyone on the composed sheet (z 0)",
                    "storey_walkable_areas": storey_areas,
                }
                if storey_areas
                else {}
            ),
        }
        (tmp / "trajectories.json").write_text(json.dumps(index, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    return folder


def export_variant(folder: Path, vr: VariantRuns, store) -> tuple[VariantRuns, Path | None]:
    """Attach ``vr``'s stored trajectories to its records and write their export to ``folder`` (when there are any)."""
    vr, trajs = with_trajectories(vr, store)
    if not trajs:
        return vr, None
    seeds = {r["run_index"]: r["seed"] for r in store.runs(vr.name, records=False)}
    return vr, write_trajectories(folder, vr, trajs, seeds=seeds)
