"""Hand-built worlds whose every distance is known: text maps through ``asi_design.world.ascii``."""

from __future__ import annotations

import numpy as np
import pytest

from asi_design.sim import SimConfig, Simulator
from asi_design.sim.config import STUDY_OCCUPANTS
from asi_design.world.ascii import world_from_ascii

CELL = 0.5
STILL = 3  # turn left on the spot: the shooter stays where it was put


def room(width: int = 60, height: int = 10, *, inner: dict | None = None, west: str = "#", east: str = "#", **kw):
    """A ``width`` x ``height`` cell box (cell 0.5 m) with exterior walls; ``inner`` maps
    ``(row_from_bottom, col) -> char`` to draw walls, exits, hiding cells inside."""
    m = np.full((height, width), ".", dtype="<U1")
    m[0, :] = m[-1, :] = "#"
    m[:, 0] = "#"
    m[:, -1] = "#"
    m[1:-1, 0] = west
    m[1:-1, -1] = east
    m[1:3, 1:3] = "S"
    for (r, c), ch in (inner or {}).items():
        m[r, c] = ch
    text = "\n".join("".join(row) for row in m[::-1])
    return world_from_ascii(text, cell=CELL, **kw)


def make_sim(world, *, study_occupants: bool = True, **overrides) -> Simulator:
    """One env on ``world``. The rules tests here check the study's occupants (a freeze, constant
    speed, the nearest goal) unless ``study_occupants=False`` gives the product's occupant model."""
    preset = overrides.pop("preset", "default")
    if study_occupants:
        overrides = {**STUDY_OCCUPANTS, **overrides}
    cfg = SimConfig.preset(preset, **overrides)
    sim = Simulator(world, config=cfg, n_envs=1, seed=0)
    sim.reset()
    return sim


def run_steps(sim: Simulator, action: int, n: int):
    """Step ``n`` times with one action; returns per-step rewards, terminated, truncated."""
    rews, terms, truncs = [], [], []
    for _ in range(n):
        _, r, te, tr = sim.step(np.array([action]))
        rews.append(float(r[0]))
        terms.append(bool(te[0]))
        truncs.append(bool(tr[0]))
        if te[0] or tr[0]:
            break
    return np.array(rews), np.array(terms), np.array(truncs)


@pytest.fixture
def corridor():
    """30 x 5 m, exterior walls all round, no exits: nothing ends an episode but the rules."""
    return room(60, 10, inner={(5, 58): "1"})
