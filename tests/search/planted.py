"""The planted problem: a corridor plan where one wing-wall place matters and the others cannot.

The plan is the 48 x 12 m corridor of ``tests/elements/test_simulation.py`` (the shooter spawns by
the west entrance; everyone walks east down the corridor to the one exit, or to the safe room).
A wing wall just inside the corridor by the entrance (``by-the-entrance``) breaks the shooter's
sight line down the corridor, where the crowd walks out: about 8-12 points less harm (60 paired
runs, greedy shooter, the study's occupants). The other places stand in the far corners of side
rooms along the north wall, where a stub changes nothing measurable (0.0-0.1 points). The
incident is cut at 60 s: every harm of these runs happens before (the same numbers as at 300 s,
2.3 times faster).
"""

from __future__ import annotations

from pathlib import Path

import yaml

from asi_design.io.registry import save_plan
from tests.elements.test_simulation import corridor_plan

PLANTED = "by-the-entrance"
PLACES = {
    PLANTED: [6.0, 7.0],
    "room-1": [2.0, 11.6],
    "room-2": [14.0, 11.6],
    "room-4": [30.0, 11.6],
    "room-5": [38.0, 11.6],
    "room-6": [46.0, 11.6],
}


def write_planted(folder: Path, *, trials_seed: int = 0, **over) -> Path:
    """Write the plan and its search file into ``folder``; returns the search file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    save_plan(corridor_plan(), folder / "corridor.yaml")
    doc = {
        "asi_search": 1,
        "name": "planted wing wall",
        "base": "corridor.yaml",
        "seed": trials_seed,
        "shooter": "greedy",
        "sim": {
            "density_speed": False,
            "door_flow": None,
            "awareness": False,
            "run_hide": False,
            "lock_shuts_out": False,
            "time_cap": 60,
        },
        "objectives": ["harm_rate"],
        "racing": {"start": 10, "step": 10, "max_runs": 200, "final_max_runs": 400},
        "precision": 2.0,
        "top": 2,
        "changes": [
            {
                "name": "wing wall",
                "element": "wing_wall",
                "places": PLACES,
                "params": {"length": [0.4, 1.6], "angle": -90},
                "cost": 1000,
            }
        ],
    }
    doc.update(over)
    path = folder / "search.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
