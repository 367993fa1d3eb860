"""``SimConfig``'s ranges as field metadata, its groups, and the serialised form they must not change.

The ranges below are written out independently of ``asi_design/sim/config.py``: each field's
bounds are probed just outside (refused, with the field's name leading the message) and just
inside (accepted, stored as given), so a bound typed wrong in the metadata fails here rather
than in a kernel that divides by it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from asi_design.core.canonical import config_hash
from asi_design.core.errors import SimulationError, UnknownNameError
from asi_design.core.fields import Spec, check_fields, number, range_text, spec_of, specs, whole
from asi_design.sim.config import LATER_FIELDS, PRESETS, SimConfig
from asi_design.sim.groups import (
    GROUPS,
    AwarenessSettings,
    CrowdSettings,
    IncidentSettings,
    OccupantSettings,
    ShooterSettings,
    SimGroups,
    fields_markdown,
)

DOC = Path(__file__).resolve().parents[2] / "docs" / "simulation.md"

# Hashes of the serialised configs (``config_hash(cfg.to_dict())``, what run stores, results.json
# and model metadata identify a configuration by), computed with the code before the ranges moved
# into metadata and the groups came. A change here orphans every stored run.
PINNED = {
    "default": "1cc337306f4f2d99619fbe14d8b2a7b5ffa83886ee6c05129726a96be50b97c0",
    "paper": "c9e9d0c330c09c7334dc6e04fc1f33a2339d723638ab479ca28cd8db433ac333",
}
CUSTOM = dict(
    occupants_range=(20, 80), occupants=40, door_flow=None, alarm_delay=None, track_exposure=True, trajectory_every=5
)
PINNED_CUSTOM = "90ab41348fdae725ba271c6381d3638d9a486f9326672cbebb025c9a84428ef3"  # paper with CUSTOM


# ---------------------------------------------------------------------- the ranges, written out
def _r(kind: str, lo=None, hi=None, *, lo_in: bool = True, hi_in: bool = True, opt: bool = False) -> dict:
    return {"kind": kind, "lo": lo, "hi": hi, "lo_in": lo_in, "hi_in": hi_in, "opt": opt}


POS, NONNEG, ANY, FLAG = _r("num", 0, lo_in=False), _r("num", 0), _r("num"), _r("flag")
POS_OFF, NONNEG_OFF = _r("num", 0, lo_in=False, opt=True), _r("num", 0, opt=True)
COUNT = _r("whole", 1)

SIM_RANGES = {
    "dt": POS,
    "time_cap": POS,
    "freeze_time": NONNEG,
    "reaction_sd": NONNEG,
    "reaction_min": NONNEG,
    "reaction_max": NONNEG,
    "occupant_speed": POS,
    "speed_sd": NONNEG,
    "speed_min": POS,
    "speed_max": POS,
    "occupants": _r("whole", 0, opt=True),
    "occupants_range": _r("pair", 0, opt=True),
    "shooter_speed": POS,
    "turn_rate": NONNEG,
    "harm_radius": NONNEG,
    "harm_needs_sight": FLAG,
    "occupant_radius": NONNEG,
    "ray_radius": NONNEG,
    "n_rays": _r("odd", 1),
    "ray_half_angle": _r("num", 0, 180),
    "ray_length": POS,
    "target_reward": ANY,
    "target_increment": ANY,
    "exterior_penalty": ANY,
    "exterior_increment": ANY,
    "interior_penalty": ANY,
    "time_penalty": ANY,
    "no_target_timeout": POS_OFF,
    "response_time": POS_OFF,
    "exterior_wall_ends": FLAG,
    "common_draws": FLAG,
    "trajectory_every": COUNT,
    "track_exposure": FLAG,
    "isovist_every": COUNT,
    "isovist_rays": COUNT,
    "shooter_present": FLAG,
    "density_speed": FLAG,
    "fd_gamma": POS,
    "jam_density": POS,
    "min_speed_factor": _r("num", 0, 1, lo_in=False),
    "door_flow": POS_OFF,
    "door_boundary": NONNEG,
    "stair_flow": POS,
    "stair_boundary": NONNEG,
    "stair_speed": POS,
    "slab_loss_db": NONNEG,
    "awareness": FLAG,
    "sight_cue_range": NONNEG,
    "shot_level_db": ANY,
    "wall_loss_db": NONNEG,
    "hearing_threshold_db": ANY,
    "alarm_delay": NONNEG_OFF,
    "premove_threat": POS,
    "premove_alarm": POS,
    "premove_sigma": NONNEG,
    "cue_every": POS,
    "run_hide": FLAG,
    "danger_radius": NONNEG,
    "lock_shuts_out": FLAG,
}
#: A probe of the key just above 0 is accepted only with the value fields bound to it (speed_min <= speed_max).
ALSO = {"speed_max": "speed_min"}


def probes(r: dict) -> list[tuple[object, bool]]:
    """``(value, accepted)`` just outside and just inside every bound of ``r``, and the wrong types."""
    kind, lo, hi = r["kind"], r["lo"], r["hi"]
    out: list[tuple[object, bool]] = [(None, r["opt"])]
    if kind == "flag":
        return out + [(True, True), (False, True), (1, False), (0, False), ("yes", False)]
    if kind == "choice":
        return out + [(o, True) for o in r["options"]] + [("nonesuch", False)]
    if kind == "text":
        return out + [("shipped", True), (5, False)]
    if kind == "num":
        if lo is not None:
            out += (
                [(math.nextafter(lo, -math.inf), False), (float(lo), True)]
                if r["lo_in"]
                else [(float(lo), False), (math.nextafter(lo, math.inf), True)]
            )
        if hi is not None:
            out += (
                [(math.nextafter(hi, math.inf), False), (float(hi), True)]
                if r["hi_in"]
                else [(float(hi), False), (math.nextafter(hi, -math.inf), True)]
            )
        if lo is None and hi is None:
            out += [(-2.5, True), (1e300, True), (0, True)]
        return out + [(math.nan, False), (math.inf, False), (-math.inf, False), ("1", False), (True, False)]
    if kind in ("whole", "odd"):
        step = 2 if kind == "odd" else 1
        out += [(lo - 1, False), (lo, True), (lo + step, True), (float(lo + step), False), (True, False), ("3", False)]
        if kind == "odd":
            out += [(lo + 1, False), (6, False)]
        return out
    if kind == "pair":
        return out + [
            ((lo, lo), True),
            ((lo, lo + 7), True),
            ([lo + 2, lo + 5], True),
            ((lo - 1, lo + 3), False),
            ((lo + 3, lo + 2), False),
            ((lo + 2.0, lo + 3), False),
            (lo + 3, False),
            ((1, 2, 3), False),
        ]
    if kind == "list":
        return out + [((64, 64), True), ([lo], True), ((), True), ((lo - 1,), False), ((64.0,), False), (64, False)]
    raise AssertionError(kind)


def _cases(ranges: dict) -> list:
    return [
        pytest.param(name, value, ok, id=f"{name}={value!r}") for name, r in ranges.items() for value, ok in probes(r)
    ]


def _stored(value):
    return tuple(value) if isinstance(value, list) else value


def test_every_field_has_a_range_and_a_written_out_expectation():
    names = [f.name for f in dataclasses.fields(SimConfig)]
    assert len(names) == 59 and sorted(names) == sorted(SIM_RANGES)
    assert [n for n, _ in specs(SimConfig)] == names  # every field declares one; none is left unchecked
    assert all(s.doc for _, s in specs(SimConfig))


@pytest.mark.parametrize("name, value, ok", _cases(SIM_RANGES))
def test_every_sim_range_is_enforced_at_its_bounds(name, value, ok):
    options = {name: value}
    if ok and name in ALSO and value is not None:
        options[ALSO[name]] = value
    if ok:
        cfg = SimConfig(**options)
        assert getattr(cfg, name) == _stored(value)
        assert SimConfig.preset("paper", **options).to_dict()[name] == (
            list(value) if isinstance(value, tuple) else value
        )
    else:
        with pytest.raises(SimulationError, match=rf"^sim config: {name} "):
            SimConfig(**options)
        with pytest.raises(SimulationError, match=rf"^sim config: {name} "):
            dataclasses.replace(SimConfig(), **options)  # replace checks too


def test_messages_say_what_the_field_accepts_in_one_line():
    cases = [
        (dict(dt=0.0), "sim config: dt must be a positive number, got 0.0"),
        (
            dict(response_time=0.0),
            "sim config: response_time must be a positive number or null (nobody comes), got 0.0",
        ),
        (dict(harm_radius=-1), "sim config: harm_radius must be a number >= 0, got -1"),
        (dict(n_rays=6), "sim config: n_rays must be an odd whole number >= 1, got 6"),
        (dict(ray_half_angle=181), "sim config: ray_half_angle must be a number within [0, 180], got 181"),
        (dict(min_speed_factor=0), "sim config: min_speed_factor must be a number within (0, 1], got 0"),
        (dict(isovist_rays=2.5), "sim config: isovist_rays must be a whole number >= 1, got 2.5"),
        (dict(shot_level_db=math.inf), "sim config: shot_level_db must be a finite number, got inf"),
        (dict(exterior_wall_ends="yes"), "sim config: exterior_wall_ends must be true or false, got 'yes'"),
        (
            dict(occupants_range=(9, 3)),
            "sim config: occupants_range must be a pair [lo, hi] of whole numbers >= 0, lo <= hi or null (one count), "
            "got (9, 3)",
        ),
        (dict(speed_min=3.0), "sim config: speed_min must be <= speed_max (2.2), got 3.0"),
        (dict(reaction_min=31.0), "sim config: reaction_min must be <= reaction_max (30.0), got 31.0"),
    ]
    for options, message in cases:
        with pytest.raises(SimulationError) as info:
            SimConfig(**options)
        assert str(info.value) == message and "\n" not in message


def test_relations_between_fields_hold_at_equality_and_fail_just_past_it():
    assert SimConfig(speed_min=2.2).speed_min == 2.2
    assert SimConfig(reaction_min=5.0, reaction_max=5.0).reaction_max == 5.0
    with pytest.raises(SimulationError, match=r"^sim config: speed_min must be <= speed_max"):
        SimConfig(speed_min=math.nextafter(2.2, 3.0))
    with pytest.raises(SimulationError, match=r"^sim config: speed_min must be <= speed_max"):
        SimConfig(speed_max=0.4)  # the default speed_min (0.5) is above it


def test_occupant_range_is_stored_as_a_tuple_of_ints_as_before():
    cfg = SimConfig(occupants_range=[np.int64(20), np.int64(80)])
    assert cfg.occupants_range == (20, 80) and all(type(v) is int for v in cfg.occupants_range)
    assert cfg.to_dict()["occupants_range"] == [20, 80]
    assert SimConfig(occupants=np.int64(40)).occupants == 40  # numpy integers are whole numbers


# ---------------------------------------------------------------------- what is stored
def test_serialised_form_and_hash_are_those_of_before_the_ranges_moved():
    for name, digest in PINNED.items():
        cfg = SimConfig.preset(name)
        assert config_hash(cfg.to_dict()) == digest == config_hash(cfg)
        assert config_hash(SimConfig.from_dict(cfg.to_dict()).to_dict()) == digest
        assert config_hash(SimConfig(**cfg.groups.flat()).to_dict()) == digest  # through the groups and back
        assert config_hash(cfg.with_groups(**{g: getattr(cfg.groups, g) for g in GROUPS}).to_dict()) == digest
    assert config_hash(SimConfig.preset("paper", **CUSTOM).to_dict()) == PINNED_CUSTOM
    assert list(SimConfig().to_dict()) == [  # flat, no group keys; the later fields only when set
        f.name for f in dataclasses.fields(SimConfig) if f.name not in LATER_FIELDS
    ]
    assert PRESETS["default"] == SimConfig() and PRESETS["paper"] == SimConfig.preset("paper")


def test_flat_api_replace_and_unknown_names_work_as_before():
    cfg = SimConfig(occupant_speed=1.3)
    assert cfg.occupant_speed == 1.3 and dataclasses.replace(cfg, occupant_speed=1.5).occupant_speed == 1.5
    assert cfg.replace(harm_radius=3.0).harm_radius == 3.0
    with pytest.raises(UnknownNameError, match="did you mean 'harm_radius'"):
        cfg.replace(harm_radus=3.0)
    with pytest.raises(UnknownNameError, match="did you mean 'occupant_speed'"):
        SimConfig.from_dict({"occupant_sped": 1.0})
    with pytest.raises(TypeError):
        SimConfig(0.1)  # keyword-only


# ---------------------------------------------------------------------- groups
GROUP_TYPES = {
    "occupants": OccupantSettings,
    "crowd": CrowdSettings,
    "awareness": AwarenessSettings,
    "incident": IncidentSettings,
    "shooter": ShooterSettings,
}
RENAMED = {
    ("occupants", "count"): "occupants",
    ("occupants", "count_range"): "occupants_range",
    ("occupants", "speed"): "occupant_speed",
    ("awareness", "enabled"): "awareness",
    ("shooter", "present"): "shooter_present",
    ("shooter", "speed"): "shooter_speed",
}


def test_every_field_is_in_exactly_one_group_with_its_type_default_and_range():
    seen: list[str] = []
    flat_fields = {f.name: f for f in dataclasses.fields(SimConfig)}
    assert tuple(GROUP_TYPES) == GROUPS == tuple(f.name for f in dataclasses.fields(SimGroups))
    for group, cls in GROUP_TYPES.items():
        for f in dataclasses.fields(cls):
            flat = cls.flat_names()[f.name]
            assert flat == RENAMED.get((group, f.name), f.name)
            assert f.type == flat_fields[flat].type and f.default == flat_fields[flat].default
            assert spec_of(cls, f.name) == spec_of(SimConfig, flat)
            seen.append(flat)
    assert sorted(seen) == sorted(flat_fields) and len(seen) == len(set(seen)) == 59


def test_groups_read_and_write_the_flat_fields():
    paper = SimConfig.preset("paper")
    g = paper.groups
    assert (
        g.occupants.speed,
        g.occupants.speed_sd,
        g.awareness.enabled,
        g.incident.no_target_timeout,
        g.shooter.harm_needs_sight,
        g.crowd.door_flow,
    ) == (1.34, 0.0, False, 20.0, False, None)
    # a mapping changes the fields it names; the rest stay the preset's
    slow = paper.with_groups(occupants={"speed": 1.0, "count": 40}, shooter={"speed": 1.5})
    assert (slow.occupant_speed, slow.occupants, slow.speed_sd, slow.shooter_speed, slow.harm_needs_sight) == (
        1.0,
        40,
        0.0,
        1.5,
        False,
    )
    assert slow == dataclasses.replace(paper, occupant_speed=1.0, occupants=40, shooter_speed=1.5)
    # an instance takes every field of its group from itself: here the default's speed spread
    assert paper.with_groups(occupants=OccupantSettings()).speed_sd == 0.26
    assert SimConfig.grouped(occupants=OccupantSettings(speed=1.3)) == SimConfig(occupant_speed=1.3)
    assert SimConfig.grouped(
        awareness=AwarenessSettings(enabled=False), crowd=CrowdSettings(door_flow=None)
    ) == SimConfig(awareness=False, door_flow=None)
    assert g.occupants.replace(speed=1.1).speed == 1.1


def test_groups_refuse_unknown_names_and_values_out_of_range_with_their_path():
    cfg = SimConfig()
    with pytest.raises(UnknownNameError, match=r"unknown sim config group 'ocupants' .*did you mean 'occupants'"):
        cfg.with_groups(ocupants={"speed": 1.0})
    with pytest.raises(UnknownNameError, match=r"unknown sim config occupants setting 'sped' .*did you mean 'speed'"):
        cfg.with_groups(occupants={"sped": 1.0})
    with pytest.raises(SimulationError, match=r"^sim config: group crowd must be a CrowdSettings or a mapping"):
        cfg.with_groups(crowd=OccupantSettings())
    with pytest.raises(SimulationError, match=r"^sim config: occupants\.speed must be a positive number, got 0"):
        cfg.with_groups(occupants={"speed": 0})
    with pytest.raises(SimulationError, match=r"^sim config: shooter\.n_rays must be an odd whole number"):
        ShooterSettings(n_rays=4)
    with pytest.raises(SimulationError, match=r"^sim config: occupants\.speed_min must be <= occupants\.speed_max"):
        OccupantSettings(speed_min=3.0)
    with pytest.raises(TypeError):
        OccupantSettings(1.3)  # keyword-only


# ---------------------------------------------------------------------- the validator itself
def test_a_spec_reads_its_bounds_open_or_closed():
    closed, half = number(ge=1, le=2)["spec"], number(gt=1, lt=2)["spec"]
    assert closed.problem(1) is None and closed.problem(2) is None
    assert half.problem(1) and half.problem(2) and half.problem(1.5) is None
    assert range_text(closed) == "[1, 2]" and range_text(half) == "(1, 2)"
    assert (
        range_text(whole(ge=0, items="pair", optional=True, null="one count")["spec"])
        == "[lo, hi], lo <= hi, each whole, >= 0; null: one count"
    )
    with pytest.raises(ValueError):
        number(gt=0, ge=0)
    with pytest.raises(ValueError):
        Spec(kind="colour")


def test_check_fields_raises_the_callers_error_type():
    @dataclasses.dataclass(frozen=True)
    class Probe:
        x: float = dataclasses.field(default=1.0, metadata=number(gt=0))

    class Mine(Exception):
        pass

    with pytest.raises(Mine, match=r"^probe: x must be a positive number, got -1$"):
        check_fields(Probe(x=-1), error=Mine, prefix="probe")
    check_fields(Probe(), error=Mine, prefix="probe")


# ---------------------------------------------------------------------- the document
_START = "<!-- sim-config-fields: generated by asi_design.sim.groups.fields_markdown; do not edit by hand -->"
_END = "<!-- /sim-config-fields -->"


def test_the_documented_table_of_fields_is_the_metadata():
    text = DOC.read_text(encoding="utf-8")
    head, rest = text.split(_START)
    body, tail = rest.split(_END)
    want = fields_markdown()
    if os.environ.get("ASI_WRITE_DOCS") == "1" and body.strip() != want.strip():
        DOC.write_text(f"{head}{_START}\n\n{want.strip()}\n\n{_END}{tail}", encoding="utf-8")
        body = want
    assert body.strip() == want.strip(), "docs/simulation.md's SimConfig tables are stale: rerun with ASI_WRITE_DOCS=1"
    rows = re.findall(r"^\| `(\w+)` \| `(\w+)` \|", body, flags=re.M)
    assert sorted(flat for flat, _ in rows) == sorted(SIM_RANGES)
    assert "| `ray_half_angle` | `ray_half_angle` | 70 | | [0, 180] | deg |" in body
    assert "| `min_speed_factor` | `min_speed_factor` | 0.05 | | (0, 1] |" in body


def test_fields_added_later_are_stored_only_when_set():
    from asi_design.sim.config import LATER_FIELDS

    cfg = SimConfig.preset("default")
    assert not set(LATER_FIELDS) & set(cfg.to_dict())
    assert SimConfig.from_dict(cfg.to_dict()) == cfg
    steep = cfg.replace(stair_flow=0.94)  # a 7.5/10 stair
    assert steep.to_dict()["stair_flow"] == 0.94 and "stair_speed" not in steep.to_dict()
    assert SimConfig.from_dict(steep.to_dict()) == steep
    assert config_hash(steep.to_dict()) != config_hash(cfg.to_dict())
