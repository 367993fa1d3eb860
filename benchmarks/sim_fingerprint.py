"""Fingerprints of the simulator's output, for checking that a kernel change is bit-identical.

Prints JSON: a short SHA-256 per scenario over the records or the raw observations, rewards and
terminal observations of a random-action run. A scenario's hash covers the record fields that
existed before the four outcomes (issue 13) under their old names (``sheltered`` = reached a
hiding place, ``sheltered_safe``), so a hash from before that change still compares;
``new_fields`` hashes what was added since (in-building counts, evacuation times, per-hiding
outcomes) over every scenario. Run it before and after a change to the kernel and compare; a change meant to
be a pure speed-up must leave every line the same. Scenarios: the reference office with the
greedy and PPO shooters (both presets, serial and threaded builds), the locked-room corridor of
``tests/elements/test_simulation.py`` with wing walls and exposure tracking, reaction-time and
occupant-count draws, six generated layouts, and 600 random steps of 64 envs.

    .venv/bin/python benchmarks/sim_fingerprint.py > before.json   # ~30 s
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _h(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


_NEW = (
    "in_building",
    "reached_hiding",
    "evacuation_times",
    "hiding_sheltered",
    "hiding_harmed",
    "sheltered_rate",
    "in_building_rate",
)
_ADDED: list = []


def _legacy(r) -> dict:
    """The record as ``to_dict`` gave it before the four outcomes; the new fields go to ``_ADDED``."""
    d = r.to_dict()
    _ADDED.append({k: d[k] for k in _NEW})
    old = {k: v for k, v in d.items() if k not in _NEW}
    old["sheltered"], old["sheltered_safe"] = d["reached_hiding"], d["sheltered"]
    old["sheltered_safe_rate"] = d["sheltered_rate"]
    return old


def _records(recs) -> str:
    return _h(json.dumps([_legacy(r) for r in recs], sort_keys=True, default=str).encode())


def main() -> int:
    from asi_design.io.registry import load_plan
    from asi_design.shooters import get_shooter
    from asi_design.sim import SimConfig, Simulator, run_episodes
    from asi_design.world.build import build_world
    from asi_design.world.generate import generate_plans
    from tests.elements.test_simulation import LOCK, WING_WALLS, corridor_plan

    office = build_world(load_plan(ROOT / "layouts" / "office.yaml"))
    corridor = build_world(corridor_plan((LOCK,) + WING_WALLS))
    out = {
        "office_greedy": _records(run_episodes(office, get_shooter("greedy"), n_runs=300, seed=1)),
        "office_greedy_paper": _records(
            run_episodes(office, get_shooter("greedy"), n_runs=200, seed=2, config=SimConfig.preset("paper"))
        ),
        "office_ppo": _records(run_episodes(office, get_shooter("ppo"), n_runs=200, seed=3)),
        "office_ppo_serial": _records(
            run_episodes(office, get_shooter("ppo"), n_runs=40, seed=3, n_envs=7, parallel=False)
        ),
        "corridor_lock_exposure": _records(
            run_episodes(
                corridor,
                get_shooter("greedy"),
                n_runs=200,
                seed=4,
                config=SimConfig.preset("default", track_exposure=True),
            )
        ),
        "corridor_ppo_react": _records(
            run_episodes(
                corridor,
                get_shooter("ppo"),
                n_runs=100,
                seed=5,
                config=SimConfig.preset("default", reaction_sd=2.0, occupants_range=(10, 60)),
            )
        ),
        "generated_ppo": _records(
            run_episodes([build_world(p) for p in generate_plans(6, seed=7)], get_shooter("ppo"), n_runs=200, seed=6)
        ),
    }
    sim = Simulator(office, config=SimConfig(occupants=100), n_envs=64, seed=9, record=True)
    sim.reset()
    rng = np.random.default_rng(0)
    h = hashlib.sha256()
    for _ in range(600):
        obs, rew, term, trunc = sim.step(rng.integers(0, 5, 64))
        h.update(obs.tobytes())
        h.update(rew.tobytes())
        h.update(sim.terminal_obs[term | trunc].tobytes())
    out["random_obs"] = h.hexdigest()[:16]
    out["random_records"] = _records(sim.pop_records())
    out["new_fields"] = _h(json.dumps(_ADDED, sort_keys=True, default=str).encode())
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
