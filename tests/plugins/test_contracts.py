"""The contract checkers of ``asi_design.testing``: every built-in keeps its contract, broken objects fail.

Each extension point has one checker (``check_element``, ``check_shooter``, ``check_loader``,
``check_metric``); they are parametrised here over the registries, so a built-in (or a
first-party plugin's item) that breaks the contract fails the suite as a third party's would.
The broken objects below are written in the test, each breaking one promise, and each failure
must say what is wrong and what to do about it.
"""

from __future__ import annotations

import importlib
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from asi_design.core.errors import PlanError, PlanFormatError
from asi_design.elements.apply import apply_element
from asi_design.elements.registry import ELEMENT_TYPES
from asi_design.elements.types import ElementResult, ElementType, Param
from asi_design.io.registry import BUILTIN_SUFFIXES, LOADERS, Loader
from asi_design.io.yaml_plan import parse_plan
from asi_design.plan.checks import require_valid
from asi_design.plan.floorplan import FloorPlan, Obstacle
from asi_design.plan.spawn import with_default_spawn
from asi_design.runs.metrics import METRICS, Metric
from asi_design.shooters.registry import SHOOTERS
from asi_design.shooters.scripted import GreedyShooter
from asi_design.sim.config import N_ACTIONS
from asi_design.testing import (
    ContractError,
    ElementCheckError,
    LoaderCheckError,
    MetricCheckError,
    ShooterCheckError,
    check_element,
    check_loader,
    check_metric,
    check_shooter,
    reference_plan,
)
from asi_design.world.raster import rasterize

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = {"yaml": ROOT / "layouts" / "office.yaml", "usd": ROOT / "layouts" / "office.usda"}
EXTRAS = {"asi_design.io.usd_plan": "pxr", "asi_design.io.ifc_plan": "ifcopenshell", "asi_design.io.dxf_plan": "ezdxf"}


def test_every_checker_raises_one_error_family_that_needs_no_pytest():
    for cls in (ElementCheckError, ShooterCheckError, LoaderCheckError, MetricCheckError):
        assert issubclass(cls, ContractError) and issubclass(cls, AssertionError)
    try:  # as a plain script would
        check_shooter(lambda: _Scalar())
    except ContractError as exc:
        assert type(exc) is ShooterCheckError and "returned a scalar" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("a scalar action passed")


# ---------------------------------------------------------------------- every built-in
@pytest.mark.parametrize("name", sorted(SHOOTERS))
def test_builtin_shooter_keeps_the_contract(name):
    check_shooter(SHOOTERS.get(name))


def _builtin_loader(module: str) -> Loader:
    if module in EXTRAS:
        pytest.importorskip(EXTRAS[module])
    return importlib.import_module(module).LOADER


@pytest.mark.parametrize("module", sorted(set(BUILTIN_SUFFIXES.values())))
def test_builtin_loader_keeps_the_contract(module, tmp_path):
    loader = _builtin_loader(module)
    if loader.name == "ifc":
        from tests.io.ifc_models import office_model

        sample = office_model(tmp_path / "office.ifc")
    elif loader.name == "dxf":  # a drawing as a CAD tool would hand it in: the office, written by the DXF writer
        from asi_design.io.registry import load_plan

        sample = tmp_path / "office.dxf"
        loader.write(load_plan(SAMPLES["yaml"]), sample)
    else:
        sample = SAMPLES[loader.name]
    check_loader(loader, sample)
    if loader.write is not None:
        check_loader(loader)  # writes the reference plan and reads it back


@pytest.mark.parametrize("name", sorted(LOADERS) or [pytest.param("", marks=pytest.mark.skip("no plugin loader"))])
def test_plugin_loader_keeps_the_contract(name):
    loader = LOADERS.get(name)
    if loader.write is None:
        pytest.skip(f"plugin loader {name!r} is read-only and ships no sample file")
    check_loader(loader)


@pytest.mark.parametrize("name", sorted(METRICS))
def test_builtin_metric_keeps_the_contract(name):
    check_metric(METRICS.get(name))


@pytest.mark.parametrize("kind", sorted(ELEMENT_TYPES))
def test_builtin_element_keeps_the_contract(kind):
    check_element(ELEMENT_TYPES.get(kind), samples=2, seed=11)


# ---------------------------------------------------------------------- elements: timed blocking
def _security_door(flags=(True, True, True)) -> ElementType:
    """A door of the reference plan (at (6, 5)) that closes at ``delay`` seconds."""

    def build(plan, p):
        band = shapely.box(5.45, 4.85, 6.55, 5.15)
        return ElementResult(
            obstacles=(
                Obstacle(
                    area=band,
                    blocks_shooter=flags[0],
                    blocks_occupants=flags[1],
                    blocks_sight=flags[2],
                    kind="security_door",
                    active_after=p["delay"],
                ),
            )
        )

    return ElementType(
        kind="security_door",
        description="a door that closes during the incident",
        build=build,
        params=(Param(name="delay", default=30.0, min=0.0, max=600.0, unit="s", doc="seconds until it closes"),),
        blocks_shooter=flags[0],
        blocks_occupants=flags[1],
        blocks_sight=flags[2],
    )


@pytest.mark.parametrize("flags", [(True, True, True), (False, True, False), (True, True, False)])
def test_check_element_accepts_a_door_that_blocks_occupants_from_30_s(flags):
    door = _security_door(flags)
    check_element(door, samples=4)
    grid = rasterize(apply_element(reference_plan(), door, {"delay": 30.0}))
    assert grid.occupant_lock_time is not None and float(np.nanmin(grid.occupant_lock_time)) == 30.0


# ---------------------------------------------------------------------- shooters: broken ones
class _Scalar:
    def act(self, obs, state):
        return 0


class _TooFew:
    def act(self, obs, state):
        return np.zeros(len(obs) - 1, np.int64)


class _Seven:
    def act(self, obs, state):
        return np.full(len(obs), 7, np.int64)


class _Floats:
    def act(self, obs, state):
        return np.full(len(obs), 1.5)


class _Names:
    def act(self, obs, state):
        return np.array(["forward"] * len(obs))


class _Unseeded:
    def __init__(self):
        self.rng = np.random.default_rng()

    def act(self, obs, state):
        return self.rng.integers(0, N_ACTIONS, len(obs))


class _Leaky:
    """Counts the episodes each env has seen and never forgets: deterministic, but episodes leak."""

    def __init__(self):
        self.seen = None

    def act(self, obs, state):
        if self.seen is None or len(self.seen) != len(obs):
            self.seen = np.zeros(len(obs), np.int64)
        self.seen += np.asarray(state.episode_step) == 0
        return self.seen % N_ACTIONS


class _Herd:
    """Every env does what the whole batch's observations say: fine alone, not beside others."""

    def act(self, obs, state):
        return np.full(len(obs), int(obs.sum() * 1000) % N_ACTIONS, np.int64)


class _Crash:
    def act(self, obs, state):
        raise KeyError("target")


@pytest.mark.parametrize(
    "shooter, message",
    [
        (_Scalar, r"returned a scalar \(0\) \(episode 0, step 0\); return one action per env .* shape \(3,\)"),
        (_TooFew, r"returned shape \(2,\), expected \(3,\)"),
        (_Seven, r"returned 7 for env 0 \(episode 0, step 0\); actions are 0\.\.4 \(0 forward, 1 forward_left"),
        (_Floats, r"returned float64 actions .*np\.int64.*cut a float"),
        (_Names, r"returned action names \('forward', \.\.\.\).*ACTION_NAMES\.index"),
        (
            _Unseeded,
            r"is not deterministic for a seed: a second fresh shooter played episode 0 differently from step \d+ .*episode_uniforms",
        ),
        (
            _Leaky,
            r"carries state from one episode into the next: episode 3, .* differs from step 0 \(action 2, then 1\).*episode_step == 0",
        ),
        (_Herd, r"depends on the batch: episode \d+ differs from step \d+ .* with 1 env instead of beside 2 others"),
        (_Crash, r"act\(obs, state\) raised KeyError: 'target' \(episode 0, step 0, 3 envs, obs of shape \(3, 38\)\)"),
    ],
    ids=lambda v: v.__name__.strip("_") if isinstance(v, type) else "",
)
def test_check_shooter_names_what_a_broken_shooter_must_fix(shooter, message):
    with pytest.raises(ShooterCheckError, match=message) as info:
        check_shooter(shooter)
    assert str(info.value).startswith(f"shooter {shooter.__qualname__}")


def test_check_shooter_takes_an_object_a_factory_or_a_class():
    check_shooter(GreedyShooter(wander=0.4))  # an object: reused, reset between runs
    check_shooter(lambda: GreedyShooter(wander=0.1))
    with pytest.raises(ShooterCheckError, match="is neither a shooter"):
        check_shooter(42)
    with pytest.raises(ShooterCheckError, match="returned str, which has no act"):
        check_shooter(lambda: "greedy")
    with pytest.raises(ShooterCheckError, match="calling it with no arguments failed: TypeError"):
        check_shooter(lambda wander: GreedyShooter(wander=wander))


def test_check_shooter_sees_a_leak_through_a_reused_object():
    with pytest.raises(
        ShooterCheckError, match="is not deterministic for a seed: the same shooter object, run again, played episode 0"
    ):
        check_shooter(_Leaky())


# ---------------------------------------------------------------------- loaders: a good one, broken ones
def _read_json(path, *, guarded=True, checked=True, spawn=True):
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        if not guarded:
            raise
        raise PlanFormatError(f"not a JSON plan: {exc}", path=str(path)) from None
    plan = parse_plan(data, path=str(path))
    if spawn:
        plan = with_default_spawn(plan)
    return require_valid(plan, str(path)) if checked else plan


def _write_json(plan: FloorPlan, path) -> None:
    Path(path).write_text(json.dumps(plan.to_dict()), encoding="utf-8")


def _json(**changes) -> Loader:
    fields = {"name": "json", "suffixes": (".json",), "read": _read_json, "write": _write_json}
    return Loader(**{**fields, **changes})


@pytest.fixture
def json_plan(tmp_path) -> Path:
    path = tmp_path / "plan.json"
    _write_json(reference_plan(), path)
    return path


def test_a_json_loader_written_by_the_rules_keeps_the_contract(json_plan):
    check_loader(_json())
    check_loader(_json(), json_plan)
    check_loader(_json(write=None), json_plan)


def test_check_loader_names_what_a_broken_loader_must_fix(json_plan, tmp_path):
    cases = [
        (
            _json(read=lambda p: _read_json(p, guarded=False)),
            r"an empty file raised JSONDecodeError: .*raise asi_design\.core\.errors\.PlanFormatError\(message, "
            r"path=str\(path\)\)",
        ),
        (_json(read=lambda p: _read_json(p).to_dict()), r"read\(plan\.json\) returned dict, not .*FloorPlan"),
        (
            _json(read=lambda p: _read_json(p, checked=False).replace(exits=())),
            r"returned a plan with \d+ errors?, first exits: .*require_valid\(plan, str\(path\)\) last",
        ),
        (
            _json(write=lambda plan, p: _write_json(plan.replace(hiding_places=plan.hiding_places[:1]), p)),
            r"read -> write -> read changes the plan of plan\.json .*hiding",
        ),
        (_json(write=lambda plan, p: None), r"write\(plan, path\) left no file at the path it was given"),
        (_json(read=_nameless), r"is refused, but the PlanError does not name the file: .*path=str\(path\)"),
        (_json(read=_lenient), r"an empty file \(garbled-0\.json\) reads as a plan"),
        (_json(suffixes=("json",)), r"suffix 'json' must be lower case and start with a dot"),
        (_json(write=None, read=lambda p: (_ for _ in ()).throw(ValueError("boom"))), r"raised ValueError: boom"),
    ]
    for loader, message in cases:
        with pytest.raises(LoaderCheckError, match=message):
            check_loader(loader, json_plan)
    no_spawn = tmp_path / "no-spawn.json"
    _write_json(reference_plan().replace(shooter_spawn=None), no_spawn)
    check_loader(_json(), no_spawn)
    with pytest.raises(LoaderCheckError, match=r"has no shooter spawn: return .*with_default_spawn\(plan\)"):
        check_loader(_json(read=lambda p: _read_json(p, spawn=False)), no_spawn)
    with pytest.raises(LoaderCheckError, match="cannot write: pass sample="):
        check_loader(_json(write=None))
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"asi_layout": 1}), encoding="utf-8")
    check_loader(_json(), json_plan, bad_files=[bad])  # refused with a PlanError: fine
    with pytest.raises(LoaderCheckError, match=r"not an asi_design\.io\.Loader"):
        check_loader(lambda p: None, json_plan)  # type: ignore[arg-type]


def _nameless(path):
    try:
        return _read_json(path)
    except PlanError as exc:
        raise PlanError(exc.message) from None


def _lenient(path):
    if Path(path).stat().st_size == 0:
        return reference_plan()
    return _read_json(path)


# ---------------------------------------------------------------------- metrics: broken ones
def _metric(function, **options) -> Metric:
    return Metric(name="probe", function=function, description="a probe", **options)


def test_a_metric_written_by_the_rules_keeps_the_contract():
    def harmed_share_late(ctx):
        r = ctx.record
        return sum(t > 10.0 for t in r.harm_times) / r.occupants if r.occupants else 0.0

    check_metric(_metric(harmed_share_late, nonnegative=True))
    check_metric(_metric(lambda ctx: ctx.record.time_to_first_harm, nonnegative=True), allow_missing=True)


def test_check_metric_names_what_a_broken_metric_must_fix():
    calls = itertools.count()
    cases = [
        (_metric(lambda ctx: math.nan), r"returned nan on run 0 \(30 occupants, .*a real run; NaN \(or None\) means"),
        (_metric(lambda ctx: "many"), r"returned str 'many' on run 0 .*return a number"),
        (_metric(lambda ctx: -1.0, nonnegative=True), r"declared nonnegative=True but returned -1\.0"),
        (_metric(lambda ctx: float(next(calls))), r"returned \d+\.0 then \d+\.0 on run 0 .*pure function"),
        (
            _metric(lambda ctx: ctx.record.harmed / ctx.record.occupants),
            r"raised ZeroDivisionError: .*no occupants; return 0 or NaN there",
        ),
        (_metric(lambda ctx: math.inf), r"returned inf on run 0 .*finite number"),
        (_metric(lambda ctx: True), r"returned bool True"),
        (_metric(lambda ctx: np.array([1.0])), r"returned ndarray"),
        (_metric(lambda ctx: None, digits=1), r"returned None on run 0"),
        (Metric(name="Harm Rate", function=len), r"lower case letters, digits and underscores"),  # type: ignore[arg-type]
        (Metric(name="harm_rate", function=len), r"is a built-in column"),  # type: ignore[arg-type]
        (Metric(name="probe", function=lambda ctx: 1.0, digits=-1), r"digits must be a whole number >= 0"),
    ]
    for metric, message in cases:
        with pytest.raises(MetricCheckError, match=message):
            check_metric(metric)
    with pytest.raises(MetricCheckError, match="returned NaN \\(or None\\) on every one of 4 real runs"):
        check_metric(_metric(lambda ctx: math.nan), allow_missing=True)
    with pytest.warns(UserWarning, match="has no description"):
        check_metric(Metric(name="probe", function=lambda ctx: 1.0))
    with pytest.raises(MetricCheckError, match=r"not an asi_design\.runs\.metrics\.Metric"):
        check_metric(("probe", len))  # type: ignore[arg-type]
