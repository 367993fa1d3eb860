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

Every field declares its range in its metadata (:mod:`asi_design.core.fields`), which one check
reads when a config is made and which docs/simulation.md's tables are written from
(:func:`asi_design.sim.groups.fields_markdown`). The 55 fields are stored flat, as the kernel, the run store and every
caller read them (``cfg.occupant_speed``); :attr:`SimConfig.groups` reads them by part of the
incident (:mod:`asi_design.sim.groups`: occupants, crowd, awareness, incident, shooter) and
:meth:`SimConfig.with_groups` / :meth:`SimConfig.grouped` write them that way:

>>> from asi_design.sim.groups import OccupantSettings
>>> cfg = SimConfig.grouped(occupants=OccupantSettings(speed=1.2), crowd={"door_flow": 1.3})
>>> (cfg.occupant_speed, cfg.groups.occupants.speed, cfg.door_flow)
(1.2, 1.2, 1.3)
>>> cfg == SimConfig(occupant_speed=1.2, door_flow=1.3)
True
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from asi_design.core.defaults import DOOR_FLOW, SLAB_LOSS_DB, STAIR_BOUNDARY, STAIR_FLOW, STAIR_SPEED
from asi_design.core.errors import SimulationError, UnknownNameError
from asi_design.core.fields import check_fields, flag, number, whole
from asi_design.core.registry import suggest

__all__ = [
    "ACTION_NAMES",
    "LATER_FIELDS",
    "N_ACTIONS",
    "OBS_TIMEOUT_SCALE",
    "PRESETS",
    "RAY_VALUES",
    "RESPONSE_TIME",
    "SELF_VALUES",
    "STUDY_EPISODE_RULES",
    "STUDY_OCCUPANTS",
    "SimConfig",
]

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

STUDY_OCCUPANTS = {
    "density_speed": False,
    "door_flow": None,
    "awareness": False,
    "run_hide": False,
    "lock_shuts_out": False,
}
"""The study's occupant model (Liu et al., section 2.2): everyone freezes ``freeze_time`` and then
walks at constant speed to the nearest exit, entrance or hiding place with room, through doors of
unlimited capacity. The ``paper`` preset uses it; ``SimConfig.preset("default", **STUDY_OCCUPANTS)``
is the product's incident with the study's occupants (``bench_env``, ``bench_study``)."""


LATER_FIELDS: dict[str, Any] = {
    "stair_flow": STAIR_FLOW,
    "stair_boundary": STAIR_BOUNDARY,
    "stair_speed": STAIR_SPEED,
    "slab_loss_db": SLAB_LOSS_DB,
}
"""Fields added after configurations were first stored, with their defaults: ``to_dict`` leaves
them out at those defaults (the stairs of issue 27), so stored hashes do not move."""


@dataclass(frozen=True, kw_only=True)
class SimConfig:
    """Rules and numbers of one incident simulation.

    Keyword-only and frozen; every field's range is its metadata and is checked on creation
    (:class:`~asi_design.core.errors.SimulationError`, one line naming the field). The fields by
    group: :attr:`groups`; the table of fields, ranges and units: docs/simulation.md.

    >>> SimConfig(occupant_speed=-1.0)
    Traceback (most recent call last):
    ...
    asi_design.core.errors.SimulationError: sim config: occupant_speed must be a positive number, got -1.0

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
        stair_flow, stair_boundary, stair_speed: a stair flight's capacity per metre of
            effective width (1.01 persons/s), the width lost each side (0.15 m) and the
            walking speed along its slope (0.918 m/s; each occupant's own speed scaled by
            ``stair_speed / occupant_speed``): the SFPE handbook's 7/11 stair
            (:data:`~asi_design.core.defaults.STAIR_FLOW`). Only buildings of several storeys
            have stairs; the capacity applies where ``door_flow`` does.

    Awareness (docs/occupants.md):
        awareness: instead of one freeze for everyone, each occupant starts to respond at its
            first cue: it sees the shooter, hears a shot, or hears the alarm; it starts to move
            a pre-movement time later. ``freeze_time`` and ``reaction_*`` then do not apply.
            Default true; ``paper`` false.
        sight_cue_range: metres within which an occupant with line of sight notices the shooter
            (30; a modelling choice: about the length of a long corridor view).
        slab_loss_db: on a building of several storeys, a shot is heard on another storey where
            ``shot_level_db - 20 log10(r / 1 m) - slab_loss_db x slabs >= hearing_threshold_db``,
            ``r`` the straight distance through the building (storey heights included) and
            ``slabs`` the floors between; the walls on the way are not counted (the slab
            dominates). 50 dB: the sound transmission class the IBC (section 1206) asks of a
            floor between dwelling units; an office slab's is similar. Sight never crosses a slab.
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

    PLAIN_BY_TO_DICT: ClassVar[bool] = True  # canonical.plain and config_hash read to_dict (LATER_FIELDS)

    # Storage stays flat: the kernel, the run store and every caller read ``cfg.occupant_speed``.
    # Each field's range is its metadata (asi_design.core.fields); __post_init__ checks them all,
    # and the groups below (OccupantSettings, ...) say which part of the incident each belongs to.
    dt: float = field(default=0.1, metadata=number(gt=0, unit="s", doc="decision step"))
    time_cap: float = field(
        default=300.0,
        metadata=number(
            gt=0, unit="s", doc="episode length limit (truncation); a `response_time` beyond it never comes"
        ),
    )
    freeze_time: float = field(
        default=3.0, metadata=number(ge=0, unit="s", doc="time occupants stand still before they move (awareness off)")
    )
    reaction_sd: float = field(
        default=0.0, metadata=number(ge=0, unit="s", doc="spread of the reaction time around `freeze_time`")
    )
    reaction_min: float = field(
        default=0.0, metadata=number(ge=0, at_most="reaction_max", unit="s", doc="shortest reaction time (clip)")
    )
    reaction_max: float = field(default=30.0, metadata=number(ge=0, unit="s", doc="longest reaction time (clip)"))
    occupant_speed: float = field(default=1.34, metadata=number(gt=0, unit="m/s", doc="mean walking speed"))
    speed_sd: float = field(
        default=0.26,
        metadata=number(ge=0, unit="m/s", doc="spread of walking speeds between people (0: constant speed)"),
    )
    speed_min: float = field(
        default=0.5, metadata=number(gt=0, at_most="speed_max", unit="m/s", doc="slowest walking speed (clip)")
    )
    speed_max: float = field(default=2.2, metadata=number(gt=0, unit="m/s", doc="fastest walking speed (clip)"))
    occupants: int | None = field(
        default=None,
        metadata=whole(ge=0, optional=True, null="the plan's count", unit="people", doc="occupants per episode"),
    )
    occupants_range: tuple[int, int] | None = field(
        default=None,
        metadata=whole(
            ge=0,
            items="pair",
            optional=True,
            null="one count",
            unit="people",
            doc="draw the count per episode, inclusive (training)",
        ),
    )
    shooter_speed: float = field(default=2.0, metadata=number(gt=0, unit="m/s", doc="forward speed"))
    turn_rate: float = field(default=120.0, metadata=number(ge=0, unit="deg/s", doc="turn speed"))
    harm_radius: float = field(default=2.7, metadata=number(ge=0, unit="m", doc="harm distance (3 yards)"))
    harm_needs_sight: bool = field(
        default=True, metadata=flag(doc="a sight-blocking cell between shooter and occupant stops harm")
    )
    occupant_radius: float = field(
        default=0.25, metadata=number(ge=0, unit="m", doc="occupant body radius for the sensor")
    )
    ray_radius: float = field(
        default=0.5, metadata=number(ge=0, unit="m", doc="sphere-cast radius of the sensor against occupants")
    )
    n_rays: int = field(default=7, metadata=whole(ge=1, odd=True, doc="rays of the sensor (a centre ray and pairs)"))
    ray_half_angle: float = field(
        default=70.0, metadata=number(ge=0, le=180, unit="deg", doc="angle of the outermost rays from the heading")
    )
    ray_length: float = field(default=20.0, metadata=number(gt=0, unit="m", doc="sensor range"))
    target_reward: float = field(default=10.0, metadata=number(doc="reward of the k-th target: reward + increment x k"))
    target_increment: float = field(default=5.0, metadata=number(doc="see `target_reward`"))
    exterior_penalty: float = field(
        default=2.0, metadata=number(doc="cost of the k-th exterior-wall hit: penalty + increment x k")
    )
    exterior_increment: float = field(default=0.2, metadata=number(doc="see `exterior_penalty`"))
    interior_penalty: float = field(
        default=0.5, metadata=number(doc="cost of an interior wall, obstacle or locked door")
    )
    time_penalty: float = field(default=0.001, metadata=number(unit="per step", doc="cost of every step"))
    no_target_timeout: float | None = field(
        default=None,
        metadata=number(gt=0, optional=True, unit="s", doc="time without a new target that ends the episode"),
    )
    response_time: float | None = field(
        default=RESPONSE_TIME,
        metadata=number(
            gt=0,
            optional=True,
            null="nobody comes",
            unit="s",
            doc="armed responders arrive and end the incident (Blair & Schweit 2014)",
        ),
    )
    exterior_wall_ends: bool = field(
        default=False,
        metadata=flag(doc="an exterior-wall touch ends the episode (else the wall just stops the shooter)"),
    )
    common_draws: bool = field(
        default=True, metadata=flag(doc="common random numbers: per-slot streams and start points over the grid")
    )
    trajectory_every: int = field(
        default=1, metadata=whole(ge=1, unit="steps", doc="how often the shooter path is recorded")
    )
    track_exposure: bool = field(default=False, metadata=flag(doc="measure sight exposure (records' `exposure_s`)"))
    isovist_every: int = field(
        default=10, metadata=whole(ge=1, unit="steps", doc="how often the visible area is measured")
    )
    isovist_rays: int = field(default=71, metadata=whole(ge=1, doc="rays of the visible-area fan"))
    shooter_present: bool = field(
        default=True, metadata=flag(doc="false: nobody shoots (`--shooter none`; the alarm sounds at 0 s)")
    )
    density_speed: bool = field(
        default=True, metadata=flag(doc="walking speed falls with the density ahead (Weidmann's fundamental diagram)")
    )
    fd_gamma: float = field(default=1.913, metadata=number(gt=0, unit="persons/m2", doc="Weidmann's shape parameter"))
    jam_density: float = field(
        default=5.4, metadata=number(gt=0, unit="persons/m2", doc="Weidmann's density at which walking stops")
    )
    min_speed_factor: float = field(
        default=0.05, metadata=number(gt=0, le=1, doc="fraction of the free speed kept in a jam")
    )
    door_flow: float | None = field(
        default=DOOR_FLOW,
        metadata=number(
            gt=0,
            optional=True,
            null="unlimited",
            unit="persons/s per m",
            doc="door and exit capacity (bottleneck experiments; SFPE: 1.3)",
        ),
    )
    door_boundary: float = field(
        default=0.0,
        metadata=number(ge=0, unit="m", doc="width taken off each side of an opening before `door_flow` (SFPE: 0.15)"),
    )
    stair_flow: float = field(
        default=STAIR_FLOW,
        metadata=number(
            gt=0,
            unit="persons/s per m",
            doc="a stair's capacity per metre of effective width (SFPE, 7/11 stair: 1.01); applies with `door_flow`",
        ),
    )
    stair_boundary: float = field(
        default=STAIR_BOUNDARY,
        metadata=number(ge=0, unit="m", doc="width taken off each side of a stair before `stair_flow` (SFPE: 0.15)"),
    )
    stair_speed: float = field(
        default=STAIR_SPEED,
        metadata=number(
            gt=0,
            unit="m/s",
            doc="walking speed along a stair's slope, as `occupant_speed` is on the flat (SFPE, 7/11 stair: 0.918)",
        ),
    )
    awareness: bool = field(
        default=True,
        metadata=flag(doc="each occupant responds to its first cue (sight, shot, alarm) instead of one freeze"),
    )
    sight_cue_range: float = field(
        default=30.0,
        metadata=number(ge=0, unit="m", doc="distance within which an occupant in line of sight notices the shooter"),
    )
    shot_level_db: float = field(default=160.0, metadata=number(unit="dB", doc="peak level of a shot at 1 m"))
    wall_loss_db: float = field(default=30.0, metadata=number(ge=0, unit="dB", doc="level lost per wall crossed"))
    slab_loss_db: float = field(
        default=SLAB_LOSS_DB,
        metadata=number(ge=0, unit="dB", doc="level lost per floor slab between storeys (IBC 1206: STC 50)"),
    )
    hearing_threshold_db: float = field(default=60.0, metadata=number(unit="dB", doc="level at which a shot is heard"))
    alarm_delay: float | None = field(
        default=60.0,
        metadata=number(ge=0, optional=True, null="no alarm", unit="s", doc="the alarm after the first shot"),
    )
    premove_threat: float = field(
        default=3.0,
        metadata=number(gt=0, unit="s", doc="median pre-movement time after seeing the shooter or hearing a shot"),
    )
    premove_alarm: float = field(
        default=42.0, metadata=number(gt=0, unit="s", doc="median pre-movement time after the alarm")
    )
    premove_sigma: float = field(default=0.15, metadata=number(ge=0, doc="lognormal spread of the pre-movement times"))
    cue_every: float = field(
        default=0.5,
        metadata=number(gt=0, unit="s", doc="time between an occupant's checks whether it sees the shooter"),
    )
    run_hide: bool = field(
        default=True,
        metadata=flag(doc="run for an exit whose route keeps clear of the shooter, else hide (the building graph)"),
    )
    danger_radius: float = field(
        default=10.0,
        metadata=number(
            ge=0, unit="m", doc="a route is not clear within this distance of where the shooter was perceived"
        ),
    )
    lock_shuts_out: bool = field(default=True, metadata=flag(doc="a locked hiding place admits nobody"))

    def __post_init__(self) -> None:
        check_fields(self, error=SimulationError, prefix="sim config")
        if (
            self.occupants_range is not None
        ):  # a list (JSON) or numpy integers become the tuple of ints the kernel reads
            lo, hi = self.occupants_range
            object.__setattr__(self, "occupants_range", (int(lo), int(hi)))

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
        return {
            "density_speed": self.density_speed,
            "door_capacity": self.door_flow is not None,
            "awareness": self.awareness,
            "run_hide": self.run_hide,
            "lock_shuts_out": self.lock_shuts_out,
        }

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

    @property
    def groups(self) -> Any:  # asi_design.sim.groups.SimGroups (that module builds on this one)
        """The fields by part of the incident: ``cfg.groups.occupants.speed`` is ``cfg.occupant_speed``.

        A view, built on each call: the config itself stays flat (its storage, hash and
        serialised form are the 55 fields). ``occupants`` and ``awareness`` cannot be groups on
        the config itself, because they are fields already (the occupant count, the awareness switch).

        >>> SimConfig(occupant_speed=1.2).groups.occupants.speed
        1.2
        """
        types, holder = _views()
        return holder(**{name: cls.of(self) for name, cls in types.items()})

    def with_groups(self, **groups: Any) -> SimConfig:
        """A copy with whole groups, or some fields of groups, replaced.

        Each keyword is a group name (:data:`GROUPS`) and its value a group instance (every field
        of that group is taken from it) or a mapping of some of the group's field names (the
        rest stay as they are here).

        Raises:
            UnknownNameError: an unknown group or group field, with a "did you mean".
            SimulationError: a value outside its range, or a value that is neither a group nor a mapping.

        >>> from asi_design.sim.groups import ShooterSettings
        >>> paper = SimConfig.preset("paper")
        >>> slow = paper.with_groups(occupants={"speed": 1.0}, shooter=ShooterSettings(speed=1.5))
        >>> (slow.occupant_speed, slow.speed_sd, slow.shooter_speed, slow.harm_needs_sight)
        (1.0, 0.0, 1.5, True)
        """
        types, _ = _views()
        changes: dict[str, Any] = {}
        for name, value in groups.items():
            cls = types.get(name)
            if cls is None:
                raise UnknownNameError(f"unknown sim config group {name!r}{suggest(name, types)}")
            if isinstance(value, Mapping):
                value = cls.of(self).replace(**value)
            elif not isinstance(value, cls):
                raise SimulationError(
                    f"sim config: group {name} must be a {cls.__name__} or a mapping of its fields, "
                    f"got {type(value).__name__}"
                )
            changes |= value.flat()
        return dataclasses.replace(self, **changes)

    @classmethod
    def grouped(cls, **groups: Any) -> SimConfig:
        """The default config with groups replaced (:meth:`with_groups`); flat keywords stay the other way in.

        >>> from asi_design.sim.groups import OccupantSettings
        >>> SimConfig.grouped(occupants=OccupantSettings(speed=1.3)) == SimConfig(occupant_speed=1.3)
        True
        """
        return cls().with_groups(**groups)

    def replace(self, **changes: Any) -> SimConfig:
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Every field, except those of :data:`LATER_FIELDS` at their defaults.

        What a configuration is stored and hashed by (run stores, results.json, model metadata):
        a field added after runs were stored is written only when it is set, so every
        configuration that leaves it alone keeps its hash and its stored runs stay its own.
        """
        d = dataclasses.asdict(self)
        if d["occupants_range"] is not None:
            d["occupants_range"] = list(d["occupants_range"])
        for name, default in LATER_FIELDS.items():
            if d[name] == default:
                del d[name]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SimConfig:
        d = dict(d)
        _check_names(d)
        if d.get("occupants_range") is not None:
            d["occupants_range"] = tuple(d["occupants_range"])
        return cls(**d)

    @classmethod
    def preset(cls, name: str = "default", **overrides: Any) -> SimConfig:
        """A named preset (``default`` or ``paper``) with some fields replaced."""
        if name not in PRESETS:
            raise UnknownNameError(f"unknown sim preset {name!r}{suggest(str(name), list(PRESETS))}")
        _check_names(overrides)
        return dataclasses.replace(PRESETS[name], **overrides)


# The group views are defined in asi_design.sim.groups, which builds them from this record's
# fields and registers them here when it loads (the package's __init__ loads it), so this module
# imports nothing of them and the two are not a circle.
_GROUP_VIEWS: dict[str, Any] = {}


def register_groups(types: Mapping[str, type], holder: type) -> None:
    """Called once by :mod:`asi_design.sim.groups`: the group classes by name, and :class:`SimGroups`."""
    _GROUP_VIEWS.update(types=dict(types), holder=holder)


def _views() -> tuple[dict[str, Any], Any]:
    return _GROUP_VIEWS["types"], _GROUP_VIEWS["holder"]


def _check_names(changes: dict[str, Any]) -> None:
    names = [f.name for f in dataclasses.fields(SimConfig)]
    for key in changes:
        if key not in names:
            raise UnknownNameError(f"unknown sim config field {key!r}{suggest(key, names)}")


PRESETS: dict[str, SimConfig] = {
    "default": SimConfig(),
    "paper": SimConfig(
        harm_needs_sight=False, speed_sd=0.0, common_draws=False, **STUDY_EPISODE_RULES, **STUDY_OCCUPANTS
    ),
}
