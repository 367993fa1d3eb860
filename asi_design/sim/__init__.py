"""The batched incident simulator: occupants on precomputed shortest paths, a shooter, its sensor.

Knows nothing of files, shapely or gymnasium: it consumes ``(Grid, NavFields)`` pairs.
"""

from asi_design.sim.config import ACTION_NAMES, N_ACTIONS, PRESETS, SimConfig
from asi_design.sim.groups import GROUPS, SimGroups
from asi_design.sim.pool import LayoutPool, World
from asi_design.sim.records import END_REASONS, OCCUPANT_STATES, EpisodeRecord, OccupantTrajectory
from asi_design.sim.simulator import PolicyState, Simulator, WorldView, run_episodes, run_key

__all__ = [
    "ACTION_NAMES",
    "END_REASONS",
    "GROUPS",
    "N_ACTIONS",
    "OCCUPANT_STATES",
    "PRESETS",
    "EpisodeRecord",
    "LayoutPool",
    "OccupantTrajectory",
    "PolicyState",
    "SimConfig",
    "SimGroups",
    "Simulator",
    "World",
    "WorldView",
    "run_episodes",
    "run_key",
]
