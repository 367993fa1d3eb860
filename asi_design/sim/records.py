"""``EpisodeRecord``: what one simulated incident leaves behind, ready for the store and stats."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "END_REASONS",
    "OCCUPANT_STATES",
    "OUTCOMES",
    "REPRESENTATIVE",
    "EpisodeRecord",
    "OccupantTrajectory",
    "representative_positions",
    "representative_runs",
]

END_REASONS = ("exterior_wall", "no_target", "nobody_left", "time_cap", "response")

OUTCOMES = {
    "evacuated": "left the building through an exit or the main entrance",
    "harmed": "harmed by the shooter (while walking, frozen or in a hiding place)",
    "sheltered": "unharmed in a hiding place when the incident ended",
    "in_building": "unharmed and still inside, not in a hiding place, when the incident ended",
}
"""The four states every occupant ends a run in, exactly one each, with the line every report
prints for them; per run their counts add up to the occupant count."""

OCCUPANT_STATES = ("in_building", "sheltered", "evacuated", "harmed", "harmed_sheltered")
"""An occupant's state in a recorded frame, by the kernel's code (``OccupantTrajectory.state``):
0 in the building, waiting or walking; 1 in a hiding place; 2 out through an exit; 3 harmed;
4 harmed in a hiding place. Codes 1-4 never return to 0."""


@dataclass(frozen=True, kw_only=True, eq=False)
class OccupantTrajectory:
    """Every occupant's position and state, frame by frame, of one recorded episode.

    Frame ``k`` is ``k * frame_dt`` seconds into the episode (the shooter's path's points:
    ``trajectory_every`` steps apart, from the start to the last whole interval; what happens in an
    incident's last part-interval is in the record only). Kept only for
    the episodes a simulation was asked to record (``Simulator(trajectories=N)``).

    Attributes:
        run_index: the episode.
        frame_dt: seconds between frames.
        x, y: float32 ``(frames, occupants)``, plan metres.
        state: int8 ``(frames, occupants)``, codes of :data:`OCCUPANT_STATES`.
    """

    run_index: int
    frame_dt: float
    x: np.ndarray
    y: np.ndarray
    state: np.ndarray

    @property
    def frames(self) -> int:
        return int(self.state.shape[0])

    @property
    def occupants(self) -> int:
        return int(self.state.shape[1]) if self.state.ndim == 2 else 0

    def counts(self, frame: int = -1) -> dict[str, int]:
        """Occupants per outcome state in ``frame`` (default the last; harmed in a hiding place is harmed).

        The last frame is the last whole interval: an incident that ends between two frames
        ends with the record's outcomes, which may count a few more harmed or out.
        """
        at = self.state[frame] if self.frames else np.zeros(0, np.int8)
        names = ("in_building", "sheltered", "evacuated", "harmed", "harmed")
        out = dict.fromkeys(OUTCOMES, 0)
        for code, n in zip(*np.unique(at, return_counts=True)):
            out[names[int(code)]] += int(n)
        return out


@dataclass(frozen=True, kw_only=True)
class EpisodeRecord:
    """One episode's outcome.

    Every occupant ends in exactly one of :data:`OUTCOMES`: ``evacuated + harmed + sheltered +
    in_building == occupants``. ``reached_hiding`` counts those who reached a hiding place,
    whatever happened there later (the harmed among them are in ``harmed``);
    ``hiding_sheltered`` and ``hiding_harmed`` split it per hiding place.
    ``evacuation_times`` are the seconds at which the evacuees got out, in order.
    Rates are fractions (0..1) of all occupants of the episode. ``time_to_first_harm`` is in
    seconds, ``None`` when nobody was harmed. ``shooter_trajectory`` holds ``[x, y]`` every
    ``trajectory_dt`` seconds, starting at the spawn point. ``exits_used`` counts evacuees per
    exit id (every open exit listed, zeros included). On a building of several storeys,
    ``storey_outcomes`` gives, per storey id, the ``evacuated``, ``harmed``, ``sheltered`` and
    ``in_building`` counts of the occupants who started there (empty, and left out of
    :meth:`to_dict`, on one storey).

    ``exposure_s`` and ``visible_area_m2`` are set only when the simulation ran with
    ``SimConfig.track_exposure`` (``None`` otherwise): the occupant-seconds during which
    unharmed occupants still in the building were in the shooter's view cone and line of sight
    (a left Riemann sum over the steps, ``dt`` per visible occupant per step), and the mean area
    of floor the shooter could see (the isovist of its view cone, sampled every
    ``isovist_every`` steps from the first).

    ``occupant_trajectory`` is set only for the episodes the simulation recorded occupants of
    (``trajectories``): every occupant's position and state per frame. It is not part of
    :meth:`to_dict` (the run store keeps it as arrays of its own) nor of equality.

    Attributes:
        seed: the run seed; with ``run_index`` it fully determines the episode.
        episode_key: the 64-bit key the episode's random stream was drawn from.
        layout: index of the world in the simulator's pool; ``plan`` its plan name.
        end_reason: one of ``END_REASONS``; ``truncated`` is true only for ``time_cap``.
    """

    seed: int
    run_index: int
    episode_key: int
    layout: int
    plan: str
    blocked_exits: tuple[str, ...]
    steps: int
    duration: float
    end_reason: str
    truncated: bool
    total_reward: float
    occupants: int
    evacuated: int
    harmed: int
    sheltered: int
    in_building: int
    reached_hiding: int
    time_to_first_harm: float | None
    harm_positions: tuple[tuple[float, float], ...] = ()
    harm_times: tuple[float, ...] = ()
    evacuation_times: tuple[float, ...] = ()
    shooter_trajectory: tuple[tuple[float, float], ...] = ()
    trajectory_dt: float = 0.1
    exits_used: dict[str, int] = field(default_factory=dict)
    hiding_sheltered: dict[str, int] = field(default_factory=dict)
    hiding_harmed: dict[str, int] = field(default_factory=dict)
    exposure_s: float | None = None
    visible_area_m2: float | None = None
    occupant_trajectory: OccupantTrajectory | None = field(default=None, compare=False, repr=False)
    storey_outcomes: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def evacuation_rate(self) -> float:
        return self.evacuated / self.occupants if self.occupants else 0.0

    @property
    def harm_rate(self) -> float:
        return self.harmed / self.occupants if self.occupants else 0.0

    @property
    def sheltered_rate(self) -> float:
        return self.sheltered / self.occupants if self.occupants else 0.0

    @property
    def in_building_rate(self) -> float:
        return self.in_building / self.occupants if self.occupants else 0.0

    def evacuated_by(self, fraction: float) -> float | None:
        """Seconds by which ``fraction`` (0..1] of the eventual evacuees were out; ``None`` without evacuees."""
        n = len(self.evacuation_times)
        if n == 0:
            return None
        k = max(1, math.ceil(fraction * n - 1e-9))
        return self.evacuation_times[k - 1]

    @property
    def exposure_per_occupant_s(self) -> float | None:
        """Seconds the average occupant of the episode spent in the shooter's sight."""
        if self.exposure_s is None:
            return None
        return self.exposure_s / self.occupants if self.occupants else 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: tuples become lists, the rates are included.

        Built field by field rather than with ``dataclasses.asdict``, whose deep copies were a
        fifth of a batch block's time; the container fields are copied below anyway.
        """
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        del d["occupant_trajectory"]  # arrays, stored apart (RunStore.add_runs): not part of the record
        d["blocked_exits"] = list(self.blocked_exits)
        d["harm_positions"] = [list(p) for p in self.harm_positions]
        d["harm_times"] = list(self.harm_times)
        d["evacuation_times"] = list(self.evacuation_times)
        d["shooter_trajectory"] = [list(p) for p in self.shooter_trajectory]
        d["exits_used"] = dict(self.exits_used)
        d["hiding_sheltered"] = dict(self.hiding_sheltered)
        d["hiding_harmed"] = dict(self.hiding_harmed)
        if self.storey_outcomes:  # a building's; one storey's records keep their form
            d["storey_outcomes"] = {k: dict(v) for k, v in self.storey_outcomes.items()}
        else:
            del d["storey_outcomes"]
        d["evacuation_rate"] = self.evacuation_rate
        d["harm_rate"] = self.harm_rate
        d["sheltered_rate"] = self.sheltered_rate
        d["in_building_rate"] = self.in_building_rate
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> EpisodeRecord:
        names = {f.name for f in dataclasses.fields(cls)}
        if "sheltered_safe" in d:  # a record from before the four outcomes: "sheltered" meant "reached"
            d = {
                **d,
                "reached_hiding": d["sheltered"],
                "sheltered": d["sheltered_safe"],
                "in_building": d["occupants"] - d["evacuated"] - d["harmed"] - d["sheltered_safe"],
            }
        kw = {k: v for k, v in d.items() if k in names}
        kw["blocked_exits"] = tuple(kw.get("blocked_exits", ()))
        kw["harm_positions"] = tuple(tuple(p) for p in kw.get("harm_positions", ()))
        kw["harm_times"] = tuple(kw.get("harm_times", ()))
        kw["evacuation_times"] = tuple(kw.get("evacuation_times", ()))
        kw["hiding_sheltered"] = dict(kw.get("hiding_sheltered", {}))
        kw["hiding_harmed"] = dict(kw.get("hiding_harmed", {}))
        kw["shooter_trajectory"] = tuple(tuple(p) for p in kw.get("shooter_trajectory", ()))
        kw["exits_used"] = dict(kw.get("exits_used", {}))
        kw["storey_outcomes"] = {k: dict(v) for k, v in kw.get("storey_outcomes", {}).items()}
        t = kw.get("time_to_first_harm")
        kw["time_to_first_harm"] = None if t is None or (isinstance(t, float) and math.isnan(t)) else float(t)
        return cls(**kw)


REPRESENTATIVE = ("typical", "most harmed", "first")
"""Why a run is worth watching, in the order :func:`representative_runs` picks them."""


def representative_positions(records: Sequence[EpisodeRecord]) -> dict[str, int]:
    """Each of :data:`REPRESENTATIVE` as its position in ``records`` (several may be the same run).

    The typical run is the one whose harm count is nearest the median (the lowest run index
    among ties), the worst (``most harmed``) the one with the most harmed (the lowest run index
    among ties), ``first`` the lowest run index. Empty without records.
    """
    if not records:
        return {}
    harmed = np.array([r.harmed for r in records], float)
    order = np.argsort([r.run_index for r in records], kind="stable")
    median = float(np.median(harmed))
    typical = int(min(order, key=lambda i: (abs(harmed[i] - median), records[i].run_index)))
    worst = int(min(order, key=lambda i: (-harmed[i], records[i].run_index)))
    return dict(zip(REPRESENTATIVE, (typical, worst, int(order[0]))))


def representative_runs(records: Sequence[EpisodeRecord], n: int = 3) -> list[tuple[int, str]]:
    """Up to ``n`` runs worth watching, as ``(position in records, why)``: typical, worst, first.

    Those of :func:`representative_positions`, each run only once (under its first reason).
    The report's replay shows these (:func:`asi_design.drawing.replay.replay_scene`), and the
    reports re-simulate them with occupants' trajectories where the batch did not record them
    (:mod:`asi_design.runs.replays`).
    """
    if n < 1:
        return []
    picks: list[tuple[int, str]] = []
    for why, i in representative_positions(records).items():
        if i not in [p for p, _ in picks]:
            picks.append((i, why))
    return picks[:n]
