"""``SimConfig``: every number of the incident simulation, in one frozen, keyword-only record.

Two presets exist. ``paper`` reproduces the reference study (Liu et al., sections 2.2-3):
constant occupant speed, harm without line of sight, ML-Agents ray layout, and the study's
training episode: it ends when the shooter touches an exterior wall or has found no new target
for 20 s. ``default`` is what the product ships: harm needs line of sight (a wall stops a shot),
walking speeds vary between people (1.34 +- 0.26 m/s, clipped 0.5-2.2 m/s; Weidmann 1993 and the
pedestrian literature summarised by Bosina & Weidmann 2017), and the incident lasts until armed
responders arrive (``response_time``, 5 min: of the 64 incidents of known duration in Blair &
Schweit, *A Study of Active Shooter Incidents in the United States Between 2000 and 2013*, FBI and
Texas State University 2014, 44 (69 %) had ended within 5 minutes, 23 within 2) or until no
occupant is left in play; an exterior wall stops the shooter like any wall. ``default`` also
draws each occupant from its own random stream (``common_draws``), so design variants share
their occupants (common random numbers). Both presets share one observation layout, so one
trained shooter model serves both; training keeps the study's episode rules
(:data:`STUDY_EPISODE_RULES`).

Occupants (``default``; docs/occupants.md has the model and its sources): walking speed falls
with the crowd ahead along Weidmann's fundamental diagram (``density_speed``), no door or exit
passes more than its capacity (``door_flow``), people start to respond when they see the
shooter, hear shots or hear the alarm, after a lognormal pre-movement time (``awareness``), and
run for an exit whose route keeps clear of where they last saw or heard the shooter, else hide
(``run_hide``). ``paper`` keeps the study's occupants (:data:`STUDY_OCCUPANTS`): a 3 s freeze for
all, constant speed, the nearest goal by path length, no congestion.

Shooter actions (``N_ACTIONS`` = 5): 0 forward, 1 forward + turn left, 2 forward + turn right,
3 turn left on the spot, 4 turn right on the spot. A turn is ``turn_rate * dt`` and is applied
before the move; left is counter-clockwise (z-up, x east, y north).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from asi_design.core.defaults import DOOR_FLOW
from asi_design.core.errors import SimulationError, UnknownNameError
from asi_design.core.registry import suggest

__all__ = ["SimConfig", "PRESETS", "N_ACTIONS", "ACTION_NAMES", "RAY_VALUES", "SELF_VALUES", "STUDY_EPISODE_RULES",
           "STUDY_OCCUPANTS", "RESPONSE_TIME", "OBS_TIMEOUT_SCALE"]

N_ACTIONS = 5
ACTION_NAMES = ("forward", "forward_left", "forward_right", "turn_left", "turn_right")
RAY_VALUES = 5  # per ray: one-hot [exterior wall, interior wall, occupant], miss flag, distance / length
SELF_VALUES = 3  # time since last target / timeout, bumped last step, elapsed / time cap

RESPONSE_TIME = 300.0
"""Seconds until armed responders end the incident in the ``default`` preset: 5 minutes, by which
69 % (44 of 64) of the incidents of known duration had ended (Blair & Schweit 2014, FBI)."""

OBS_TIMEOUT_SCALE = 20.0
"""Seconds the "time since the last target" observation is divided by when ``no_target_timeout``
is off: the study's timeout, the scale the shipped shooter learned (the value is clipped at 1)."""

STUDY_EPISODE_RULES = {"exterior_wall_ends": True, "no_target_timeout": 20.0, "response_time": None}
"""The study's training episode (Liu et al., section 2.3): an exterior-wall touch ends it, so
does 20 s without a new target, and nobody responds. The ``paper`` preset and training use it."""

STUDY_OCCUPANTS = {"density_speed": False, "door_flow": None, "awareness": False, "run_hide": False,
                   "lock_shuts_out": False}
"""The study's occupant model (Liu et al., section 2.2): everyone freezes ``freeze_time`` and then
walks at constant speed to the nearest exit, entrance or hiding place with room, through doors of
unlimited capacity. The ``paper`` preset uses it; ``SimConfig.preset("default", **STUDY_OCCUPANTS)``
is the product's incident with the study's occupants (``bench_env``, ``bench_study``)."""

@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """Rules and numbers of one incident simulation.

    Attributes:
        dt: decision step in seconds (Unity fixed step 0.02 s x decision period 5).
        time_cap: episode length limit in seconds; reaching it truncates the episode.
        freeze_time: seconds occupants stand still before they react (the freeze response).
        reaction_sd: standard deviation of the per-occupant reaction time around
            ``freeze_time`` (0 = everyone reacts at once), clipped to ``reaction_min..reaction_max``.
        occupant_speed: mean walking speed, m/s.
        speed_sd: per-occupant speed standard deviation (0 = constant speed), clipped to
            ``speed_min..speed_max``.
        occupants: occupants per episode; ``None`` takes the plan's count (``Grid.meta``
            ``occupant_count``, else 100).
        occupants_range: ``(lo, hi)`` inclusive: draw the count per episode (training).
        shooter_speed: m/s when moving forward.
        turn_rate: degrees per second of a turn action.
        harm_radius: metres within which an unharmed occupant is harmed (3 yards).
        harm_needs_sight: a sight-blocking cell between shooter and occupant prevents harm.
        occupant_radius: occupant body radius for the sensor, metres.
        ray_radius: sphere-cast radius of the sensor against occupants (ML-Agents casts spheres
            of 0.5 m by default); walls are traced as thin rays.
        n_rays, ray_half_angle, ray_length: the ray sensor (7 rays over +-70 deg, 20 m).
        target_reward, target_increment: a target gives ``target_reward + target_increment * count``.
        exterior_penalty, exterior_increment: an exterior-wall hit costs
            ``exterior_penalty + exterior_increment * count``.
        exterior_wall_ends: an exterior-wall hit ends the episode (the study's training rule);
            false: the wall stops the shooter like an interior wall.
        interior_penalty: an interior-wall (or obstacle, or locked door) hit costs this.
        time_penalty: per step.
        no_target_timeout: seconds without a new target that end the episode; ``None``: never
            (the observation then scales that time by :data:`OBS_TIMEOUT_SCALE`).
        response_time: seconds after which armed responders end the incident (end reason
            ``response``); ``None``: nobody comes. ``time_cap`` truncates either way, so a
            response later than the cap never arrives.
        common_draws: draw each occupant slot (start point, speed, reaction time) and the shooter
            spawn from its own stream keyed by the episode and the slot, start points as
            candidates over the whole grid kept where they fall on walkable floor, so two
            designs run with one seed share every occupant whose start is walkable in both
            (common random numbers). ``False``: one sequential stream per episode over the
            floor-cell list, the study reproduction's draws.
        trajectory_every: record the shooter position every this many steps.
        track_exposure: measure how much the shooter sees (records get ``exposure_s`` and
            ``visible_area_m2``): every step, the unharmed occupants still in the building
            within the sensor's cone (``ray_half_angle``, ``ray_length``) and in line of sight;
            every ``isovist_every`` steps, the area of that cone up to the first sight-blocking
            cell, from a fan of ``isovist_rays`` rays. Off by default (training does not need
            it); it never changes an episode's course.
        shooter_present: ``False``: nobody shoots (``--shooter none``): the shooter neither
            moves, harms nor is seen or heard, and the alarm sounds at 0 s (a drill).

    Congestion (docs/occupants.md):
        density_speed: walking speed falls with the density of people just ahead along
            Weidmann's fundamental diagram, ``v = v0 (1 - exp(-fd_gamma (1/rho - 1/jam_density)))``
            (U. Weidmann, *Transporttechnik der Fussgänger*, Schriftenreihe des IVT 90, ETH
            Zürich 1993), never below ``min_speed_factor`` of the free speed. ``rho`` (persons/m2)
            counts the others in the 1.5 m x 1.5 m of floor (walkable part only) centred 0.5 m
            ahead along the occupant's path. Default true; ``paper`` false.
        fd_gamma: 1.913 1/m2, Weidmann's fitted shape parameter.
        jam_density: 5.4 persons/m2, Weidmann's density at which walking stops.
        min_speed_factor: 0.05: the fraction of free speed people keep in a jam (a shuffle);
            Weidmann's curve reaches 0 at ``jam_density``, which on a grid without body
            exclusion could stop a crowd for good. A modelling choice.
        door_flow: persons/s per metre of clear width that a door or exit passes at most:
            1.9, the bottleneck experiments (Seyfried et al. 2009, Kretz et al. 2006;
            :data:`~asi_design.core.defaults.DOOR_FLOW`); the SFPE handbook's design value is
            1.3 per metre of effective width (Nelson & Mowrer, *Emergency movement*, SFPE
            Handbook of Fire Protection Engineering, 3rd ed. 2002), with
            ``door_boundary`` 0.15. ``None`` (``paper``): unlimited.
        door_boundary: metres taken off each side of an opening's clear width before
            ``door_flow`` applies (SFPE's boundary layer: 0.15 m for doors); default 0.

    Awareness (docs/occupants.md):
        awareness: instead of one freeze for everyone, each occupant starts to respond at its
            first cue: it sees the shooter, hears a shot, or hears the alarm; it starts to move
            a pre-movement time later. ``freeze_time`` and ``reaction_*`` then do not apply.
            Default true; ``paper`` false.
        sight_cue_range: metres within which an occupant with line of sight notices the shooter
            (30; a modelling choice: about the length of a long corridor view).
        shot_level_db, wall_loss_db, hearing_threshold_db: a shot is heard where
            ``shot_level_db - 20 log10(r / 1 m) - wall_loss_db x walls >= hearing_threshold_db``,
            ``r`` the distance and ``walls`` the walls crossed on the straight line: spherical
            spreading (the inverse-square law) from the peak level of a handgun at 1 m (160 dB;
            Kardous et al., *Noise exposure assessment and abatement strategies at an indoor
            firing range*, Applied Occupational and Environmental Hygiene 2003, measured peaks
            of about 155-168 dB), 30 dB per wall (below the sound transmission class of common
            gypsum-board partitions in Halliwell, Nightingale, Warnock & Birta, *Gypsum board
            walls: transmission loss data*, NRC Canada IR-761 1998, because a muzzle blast is
            rich in the low frequencies walls stop least), and 60 dB, an impulse clearly above an
            office's 45-55 dBA background. So a shot is heard everywhere one wall away, within
            about 100 m two walls away and within about 3 m three walls away.
        alarm_delay: seconds after the first shot when the building's alarm sounds for
            everyone; ``None``: no alarm. Default 60 (an assumption about a monitored building:
            no published value exists). Without a shooter the alarm sounds at 0 s.
        premove_threat, premove_alarm, premove_sigma: the pre-movement time after the cue is
            lognormal, ``median x exp(premove_sigma x z)`` with ``z`` standard normal, drawn once
            per occupant: median ``premove_threat`` (3 s, the study's freeze) after seeing the
            shooter or hearing a shot, ``premove_alarm`` (42 s) after the alarm;
            ``premove_sigma`` 0.15. The alarm's distribution runs through the 1st and 99th
            percentiles (30 and 60 s) of pre-movement in offices with good fire safety
            management and an alarm (BSI PD 7974-6:2004, after Purser & Bensilum, *Quantification
            of behaviour for engineering design standards and escape time calculations*, Safety
            Science 2001); the lognormal form is the one evacuation drills fit (Forssberg,
            Kjellström, Frantzich, Mossberg & Nilsson, *The variation of pre-movement time in
            building evacuation*, Fire Technology 2019).
        cue_every: seconds between an occupant's checks whether it sees the shooter (0.5).

    Run or hide (docs/occupants.md):
        run_hide: an occupant that knows where the shooter is (it saw or heard it) runs for the
            nearest exit whose route on the building graph keeps clear of that place (a farther
            exit if need be), else takes the nearest hiding place with room on such a route,
            else stays where it is (hides in place) until it learns more; routes are re-checked
            whenever it sees or hears the shooter somewhere new, a door closes or a hiding
            place fills or locks (the run-hide-fight guidance: U.S. Department of Homeland
            Security, *Active Shooter: How to Respond*, 2008). Without it (``paper``) everyone
            walks to the nearest exit, entrance or hiding place with room. Default true.
        danger_radius: metres: a route is not clear when it passes through the graph node
            (room, corridor segment, door) where the shooter was perceived, or a node whose
            representative point lies within this distance of that place (10; a modelling
            choice, about one corridor segment).
        lock_shuts_out: a hiding place that locks (``lockable_room``) admits nobody once locked;
            those on their way choose again. Default true; ``paper`` false (anyone gets in).
    """

    dt: float = 0.1
    time_cap: float = 300.0
    freeze_time: float = 3.0
    reaction_sd: float = 0.0
    reaction_min: float = 0.0
    reaction_max: float = 30.0
    occupant_speed: float = 1.34
    speed_sd: float = 0.26
    speed_min: float = 0.5
    speed_max: float = 2.2
    occupants: int | None = None
    occupants_range: tuple[int, int] | None = None
    shooter_speed: float = 2.0
    turn_rate: float = 120.0
    harm_radius: float = 2.7
    harm_needs_sight: bool = True
    occupant_radius: float = 0.25
    ray_radius: float = 0.5
    n_rays: int = 7
    ray_half_angle: float = 70.0
    ray_length: float = 20.0
    target_reward: float = 10.0
    target_increment: float = 5.0
    exterior_penalty: float = 2.0
    exterior_increment: float = 0.2
    interior_penalty: float = 0.5
    time_penalty: float = 0.001
    no_target_timeout: float | None = None
    response_time: float | None = RESPONSE_TIME
    exterior_wall_ends: bool = False
    common_draws: bool = True
    trajectory_every: int = 1
    track_exposure: bool = False
    isovist_every: int = 10
    isovist_rays: int = 71
    shooter_present: bool = True
    density_speed: bool = True
    fd_gamma: float = 1.913
    jam_density: float = 5.4
    min_speed_factor: float = 0.05
    door_flow: float | None = DOOR_FLOW
    door_boundary: float = 0.0
    awareness: bool = True
    sight_cue_range: float = 30.0
    shot_level_db: float = 160.0
    wall_loss_db: float = 30.0
    hearing_threshold_db: float = 60.0
    alarm_delay: float | None = 60.0
    premove_threat: float = 3.0
    premove_alarm: float = 42.0
    premove_sigma: float = 0.15
    cue_every: float = 0.5
    run_hide: bool = True
    danger_radius: float = 10.0
    lock_shuts_out: bool = True

    def __post_init__(self) -> None:
        optional = ("no_target_timeout", "response_time", "door_flow")
        positive = ("dt", "time_cap", "occupant_speed", "shooter_speed", "ray_length", "no_target_timeout",
                    "response_time", "fd_gamma", "jam_density", "door_flow", "premove_threat", "premove_alarm",
                    "cue_every")
        for name in positive:
            v = getattr(self, name)
            if v is None and name in optional:
                continue  # off
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise SimulationError(f"sim config: {name} must be a positive number"
                                      f"{' or null (off)' if name in optional else ''}"
                                      f", got {v!r}")
        for name in ("freeze_time", "reaction_sd", "speed_sd", "harm_radius", "occupant_radius", "ray_radius", "turn_rate",
                     "door_boundary", "sight_cue_range", "wall_loss_db", "premove_sigma", "danger_radius",
                     "alarm_delay"):
            if name == "alarm_delay" and self.alarm_delay is None:
                continue
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise SimulationError(f"sim config: {name} must be a number >= 0, got {v!r}")
        if self.n_rays < 1 or self.n_rays % 2 == 0:
            raise SimulationError(f"sim config: n_rays must be odd and >= 1, got {self.n_rays}")
        if not 0 <= self.ray_half_angle <= 180:
            raise SimulationError(f"sim config: ray_half_angle must be within 0..180, got {self.ray_half_angle}")
        if not 0 < self.speed_min <= self.speed_max:
            raise SimulationError("sim config: need 0 < speed_min <= speed_max")
        if self.occupants is not None and self.occupants < 0:
            raise SimulationError(f"sim config: occupants must be >= 0, got {self.occupants}")
        if self.occupants_range is not None:
            lo, hi = self.occupants_range
            if not 0 <= lo <= hi:
                raise SimulationError(f"sim config: occupants_range must be 0 <= lo <= hi, got {self.occupants_range}")
            object.__setattr__(self, "occupants_range", (int(lo), int(hi)))
        if self.trajectory_every < 1:
            raise SimulationError("sim config: trajectory_every must be >= 1")
        for name in ("isovist_every", "isovist_rays"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise SimulationError(f"sim config: {name} must be a whole number >= 1, got {v!r}")
        for name in ("shot_level_db", "hearing_threshold_db"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise SimulationError(f"sim config: {name} must be a number (dB), got {v!r}")
        if not (isinstance(self.min_speed_factor, (int, float)) and 0 < self.min_speed_factor <= 1):
            raise SimulationError(f"sim config: min_speed_factor must be within (0, 1], got {self.min_speed_factor!r}")
        for name in ("track_exposure", "exterior_wall_ends", "common_draws", "shooter_present", "density_speed",
                     "awareness", "run_hide", "lock_shuts_out"):
            if not isinstance(getattr(self, name), bool):
                raise SimulationError(f"sim config: {name} must be true or false, got {getattr(self, name)!r}")

    @property
    def occupant_model(self) -> str:
        """``study`` (the reference study's occupants), ``behavioural`` (every part of the product's
        model on) or ``custom``; :meth:`occupant_parts` says which parts are on."""
        on = self.occupant_parts()
        if not any(on.values()):
            return "study"
        return "behavioural" if all(on.values()) else "custom"

    def occupant_parts(self) -> dict[str, bool]:
        """Which parts of the occupant model are on: congestion (speed and door capacity), awareness, run or hide."""
        return {"density_speed": self.density_speed, "door_capacity": self.door_flow is not None,
                "awareness": self.awareness, "run_hide": self.run_hide, "lock_shuts_out": self.lock_shuts_out}

    @property
    def obs_dim(self) -> int:
        return self.n_rays * RAY_VALUES + SELF_VALUES

    @property
    def cap_steps(self) -> int:
        return int(round(self.time_cap / self.dt))

    @property
    def timeout_steps(self) -> int:
        """Steps without a new target that end the episode, or that the observation is scaled by when off."""
        return int(round((self.no_target_timeout or OBS_TIMEOUT_SCALE) / self.dt))

    @property
    def response_steps(self) -> int | None:
        """Steps until armed response, or ``None`` when nobody responds."""
        return None if self.response_time is None else int(round(self.response_time / self.dt))

    @property
    def ray_angles_deg(self) -> tuple[float, ...]:
        """Ray angles relative to the heading, ML-Agents order: centre, then +k, -k alternating."""
        per_side = self.n_rays // 2
        step = self.ray_half_angle / per_side if per_side else 0.0
        out = [0.0]
        for k in range(1, per_side + 1):
            out += [k * step, -k * step]
        return tuple(out)

    def replace(self, **changes: Any) -> "SimConfig":
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        if d["occupants_range"] is not None:
            d["occupants_range"] = list(d["occupants_range"])
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "SimConfig":
        d = dict(d)
        _check_names(d)
        if d.get("occupants_range") is not None:
            d["occupants_range"] = tuple(d["occupants_range"])
        return cls(**d)

    @classmethod
    def preset(cls, name: str = "default", **overrides: Any) -> "SimConfig":
        """A named preset (``default`` or ``paper``) with some fields replaced."""
        if name not in PRESETS:
            raise UnknownNameError(f"unknown sim preset {name!r}{suggest(str(name), list(PRESETS))}")
        _check_names(overrides)
        return dataclasses.replace(PRESETS[name], **overrides)


def _check_names(changes: dict[str, Any]) -> None:
    names = [f.name for f in dataclasses.fields(SimConfig)]
    for key in changes:
        if key not in names:
            raise UnknownNameError(f"unknown sim config field {key!r}{suggest(key, names)}")


PRESETS: dict[str, SimConfig] = {
    "default": SimConfig(),
    "paper": SimConfig(harm_needs_sight=False, speed_sd=0.0, common_draws=False, **STUDY_EPISODE_RULES,
                       **STUDY_OCCUPANTS),
}
