"""``SimConfig`` by part of the incident: five groups of its flat fields, and the docs' field tables.

The 55 fields stay flat on :class:`~asi_design.sim.config.SimConfig` (the kernel, the run store
and stored hashes read them so); a group is a frozen view of some of them, read from a config
(``cfg.groups.occupants.speed``) and written back into one (``cfg.with_groups(...)``,
``SimConfig.grouped(...)``). A group's field names drop the prefix the group already says
(``occupants.speed`` is ``occupant_speed``), and take their defaults and ranges from the flat
field, so each range is written once, in ``config.py``'s metadata.

>>> from asi_design.sim.config import SimConfig
>>> SimConfig.grouped(crowd=CrowdSettings(door_flow=1.3)).door_flow
1.3
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from asi_design.core.errors import SimulationError, UnknownNameError
from asi_design.core.fields import check_fields, range_text, show_value, specs
from asi_design.core.registry import suggest
from asi_design.sim.config import PRESETS, SimConfig, register_groups

__all__ = [
    "GROUPS",
    "GROUP_TYPES",
    "AwarenessSettings",
    "CrowdSettings",
    "IncidentSettings",
    "OccupantSettings",
    "ShooterSettings",
    "SimGroups",
    "fields_markdown",
]


# ---------------------------------------------------------------------- groups
# The five parts of an incident, each a view of some of SimConfig's flat fields (the group's
# field names drop a prefix the group already says: occupants.speed is occupant_speed). The
# flat fields stay the storage; a group is read from a config (cfg.groups) and written back into
# one (cfg.with_groups), so the kernel, the run store and stored hashes never see a group.
GROUPS = ("occupants", "crowd", "awareness", "incident", "shooter")
"""The groups of :class:`SimConfig`'s fields, in the order :attr:`SimConfig.groups` lists them."""

_SIM_FIELDS = {f.name: f for f in dataclasses.fields(SimConfig)}


def _in(flat: str) -> Any:
    """A group's field for the flat field ``flat``: its default and its range, plus the name it is stored under."""
    f = _SIM_FIELDS[flat]
    return field(default=f.default, metadata={**f.metadata, "flat": flat})


class _Group:
    """What every group shares: its own range check, its flat names, reading from and writing to a config."""

    group: ClassVar[str]

    def __post_init__(self) -> None:
        check_fields(self, error=SimulationError, prefix="sim config", path=f"{self.group}.")

    @classmethod
    def flat_names(cls) -> dict[str, str]:
        """Group field name -> the :class:`SimConfig` field it is stored in."""
        return {f.name: f.metadata["flat"] for f in dataclasses.fields(cls)}  # type: ignore[arg-type]

    @classmethod
    def of(cls, config: SimConfig) -> Any:
        """This group of ``config``."""
        return cls(**{name: getattr(config, flat) for name, flat in cls.flat_names().items()})

    def flat(self) -> dict[str, Any]:
        """The group as :class:`SimConfig` keyword options (``{"occupant_speed": 1.34, ...}``)."""
        return {flat: getattr(self, name) for name, flat in self.flat_names().items()}

    def replace(self, **changes: Any) -> Any:
        """A copy with some fields changed; an unknown name gets a "did you mean"."""
        _check_group_names(self.group, type(self), changes)
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


def _check_group_names(group: str, cls: type, changes: Mapping[str, Any]) -> None:
    names = [f.name for f in dataclasses.fields(cls)]
    for key in changes:
        if key not in names:
            raise UnknownNameError(f"unknown sim config {group} setting {key!r}{suggest(str(key), names)}")


@dataclass(frozen=True, kw_only=True)
class OccupantSettings(_Group):
    """Who the occupants are, how fast they walk and where they go (``SimConfig.groups.occupants``).

    >>> OccupantSettings(speed=1.2).flat()["occupant_speed"]
    1.2
    """

    group: ClassVar[str] = "occupants"
    count: int | None = _in("occupants")
    count_range: tuple[int, int] | None = _in("occupants_range")
    speed: float = _in("occupant_speed")
    stair_speed: float = _in("stair_speed")
    speed_sd: float = _in("speed_sd")
    speed_min: float = _in("speed_min")
    speed_max: float = _in("speed_max")
    run_hide: bool = _in("run_hide")
    danger_radius: float = _in("danger_radius")
    lock_shuts_out: bool = _in("lock_shuts_out")


@dataclass(frozen=True, kw_only=True)
class CrowdSettings(_Group):
    """How a crowd slows its members and how much a door lets through (``SimConfig.groups.crowd``).

    >>> CrowdSettings(door_flow=1.3, door_boundary=0.15).flat()["door_boundary"]
    0.15
    """

    group: ClassVar[str] = "crowd"
    density_speed: bool = _in("density_speed")
    fd_gamma: float = _in("fd_gamma")
    jam_density: float = _in("jam_density")
    min_speed_factor: float = _in("min_speed_factor")
    door_flow: float | None = _in("door_flow")
    door_boundary: float = _in("door_boundary")
    stair_flow: float = _in("stair_flow")
    stair_boundary: float = _in("stair_boundary")


@dataclass(frozen=True, kw_only=True)
class AwarenessSettings(_Group):
    """When each occupant starts to move: its cues and pre-movement time, or the study's freeze (``groups.awareness``).

    ``enabled`` is ``SimConfig.awareness``; with it off, ``freeze_time`` and ``reaction_*`` apply.

    >>> AwarenessSettings(enabled=False).flat()["awareness"]
    False
    """

    group: ClassVar[str] = "awareness"
    enabled: bool = _in("awareness")
    freeze_time: float = _in("freeze_time")
    reaction_sd: float = _in("reaction_sd")
    reaction_min: float = _in("reaction_min")
    reaction_max: float = _in("reaction_max")
    sight_cue_range: float = _in("sight_cue_range")
    shot_level_db: float = _in("shot_level_db")
    wall_loss_db: float = _in("wall_loss_db")
    slab_loss_db: float = _in("slab_loss_db")
    hearing_threshold_db: float = _in("hearing_threshold_db")
    alarm_delay: float | None = _in("alarm_delay")
    premove_threat: float = _in("premove_threat")
    premove_alarm: float = _in("premove_alarm")
    premove_sigma: float = _in("premove_sigma")
    cue_every: float = _in("cue_every")


@dataclass(frozen=True, kw_only=True)
class IncidentSettings(_Group):
    """The episode: its step, what ends it, how its random draws are made and what is recorded (``groups.incident``).

    >>> IncidentSettings(response_time=None).flat()["response_time"] is None
    True
    """

    group: ClassVar[str] = "incident"
    dt: float = _in("dt")
    time_cap: float = _in("time_cap")
    no_target_timeout: float | None = _in("no_target_timeout")
    response_time: float | None = _in("response_time")
    exterior_wall_ends: bool = _in("exterior_wall_ends")
    common_draws: bool = _in("common_draws")
    trajectory_every: int = _in("trajectory_every")
    track_exposure: bool = _in("track_exposure")
    isovist_every: int = _in("isovist_every")
    isovist_rays: int = _in("isovist_rays")


@dataclass(frozen=True, kw_only=True)
class ShooterSettings(_Group):
    """The shooter: whether there is one, its movement, harm, ray sensor and training rewards (``groups.shooter``).

    >>> ShooterSettings(speed=2.5).flat()["shooter_speed"]
    2.5
    """

    group: ClassVar[str] = "shooter"
    present: bool = _in("shooter_present")
    speed: float = _in("shooter_speed")
    turn_rate: float = _in("turn_rate")
    harm_radius: float = _in("harm_radius")
    harm_needs_sight: bool = _in("harm_needs_sight")
    occupant_radius: float = _in("occupant_radius")
    ray_radius: float = _in("ray_radius")
    n_rays: int = _in("n_rays")
    ray_half_angle: float = _in("ray_half_angle")
    ray_length: float = _in("ray_length")
    target_reward: float = _in("target_reward")
    target_increment: float = _in("target_increment")
    exterior_penalty: float = _in("exterior_penalty")
    exterior_increment: float = _in("exterior_increment")
    interior_penalty: float = _in("interior_penalty")
    time_penalty: float = _in("time_penalty")


GROUP_TYPES: dict[str, type[_Group]] = {
    c.group: c for c in (OccupantSettings, CrowdSettings, AwarenessSettings, IncidentSettings, ShooterSettings)
}


@dataclass(frozen=True, kw_only=True)
class SimGroups:
    """All five groups of one :class:`SimConfig`, as :attr:`SimConfig.groups` reads them.

    >>> g = SimConfig.preset("paper").groups
    >>> (g.occupants.speed_sd, g.incident.no_target_timeout, g.shooter.harm_needs_sight)
    (0.0, 20.0, False)
    >>> SimConfig(**g.flat()) == SimConfig.preset("paper")
    True
    """

    occupants: OccupantSettings
    crowd: CrowdSettings
    awareness: AwarenessSettings
    incident: IncidentSettings
    shooter: ShooterSettings

    def flat(self) -> dict[str, Any]:
        """Every field as :class:`SimConfig` keyword options."""
        out: dict[str, Any] = {}
        for name in GROUPS:
            out |= getattr(self, name).flat()
        return out


def fields_markdown() -> str:
    """Every field's group, default, ``paper`` value, range, unit and meaning, as the tables of docs/simulation.md.

    Written from the fields' metadata, so the document cannot drift from what ``SimConfig``
    accepts: ``tests/sim/test_config_fields.py`` compares the two (and rewrites the document's
    tables when run with ``ASI_WRITE_DOCS=1``).

    >>> print(fields_markdown().splitlines()[4])
    | `occupants` | `count` | null | | whole, >= 0; null: the plan's count | people | occupants per episode |
    """
    paper, spec = PRESETS["paper"], dict(specs(SimConfig))
    lines: list[str] = []
    for name in GROUPS:
        cls = GROUP_TYPES[name]
        lines += [
            f"`{name}` ({cls.__name__}): {(cls.__doc__ or '').splitlines()[0].split(' (')[0].lower()}.",
            "",
            "| field | in the group | default | `paper` | range | unit | meaning |",
            "|---|---|---|---|---|---|---|",
        ]
        for short, flat in cls.flat_names().items():
            s, default, in_paper = spec[flat], _SIM_FIELDS[flat].default, getattr(paper, flat)
            differs = show_value(in_paper) if in_paper != default else ""
            lines.append(
                f"| `{flat}` | `{short}` | {show_value(default)} | {differs} | {range_text(s)} | {s.unit} | "
                f"{s.doc} |".replace("|  |", "| |")
            )
        lines.append("")
    return "\n".join(lines)


register_groups(GROUP_TYPES, SimGroups)
