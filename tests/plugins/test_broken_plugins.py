"""Plugin code that fails at run time: one line naming the plugin, exit code 3, nothing half-written.

The broken plugin is a real distribution, ``asi-broken-kit`` 0.1.0, built from its own
``pyproject.toml`` and pip-installed (offline, no build isolation) into a temporary target that
is put on ``sys.path``, exactly as the third-party tests in ``test_plugins.py`` install theirs.
It provides loaders that raise ``ValueError`` or let ``json.JSONDecodeError`` escape, shooters
whose ``act`` returns a scalar, too few actions, action names, an action of 7 or 1.5, a metric
that fails on demand and an element whose ``build`` raises; and shooters that return the same
valid actions as int64, as whole floats and as a list, which must give the same numbers.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from asi_design.core.errors import PluginError, SimulationError
from asi_design.io.registry import LOADERS
from asi_design.plugins.manager import plugin_infos, reset_plugins
from asi_design.shooters.registry import get_shooter, shooter_label
from asi_design.shooters.scripted import GreedyShooter
from asi_design.sim import N_ACTIONS, SimConfig, Simulator, run_episodes
from asi_design.sim.simulator import checked_actions
from asi_design.world.build import build_world
from tests.conftest import SMALL_PLAN_YAML
from tests.plugins.test_plugins import _fake_dist, _package, _pip_install

KIT = "plugin 'broken_kit' (asi-broken-kit 0.1.0)"
ACTIONS = "0..4 (0 forward, 1 forward_left, 2 forward_right, 3 turn_left, 4 turn_right)"
FRAGILE_ENV = "ASI_BROKEN_KIT_FRAGILE"

BROKEN_KIT = {
    "pyproject.toml": """
        [build-system]
        requires = ["setuptools>=68"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "asi-broken-kit"
        version = "0.1.0"
        dependencies = ["asi-design"]

        [project.entry-points.asi_design]
        broken_kit = "asi_broken_kit"

        [tool.setuptools]
        packages = ["asi_broken_kit"]
    """,
    "asi_broken_kit/__init__.py": '''
        """Loaders, shooters, a metric and an element that break the plugin contract on purpose."""

        import json
        import os

        import numpy as np
        from shapely.geometry import Point

        from asi_design.elements.types import ElementResult, ElementType, Param
        from asi_design.io.registry import Loader
        from asi_design.plugins.hookspecs import hookimpl
        from asi_design.runs.metrics import Metric


        def _raises(path):
            raise ValueError("no walls in this file")


        def _json(path):
            return json.loads(path.read_text(encoding="utf-8"))  # a JSONDecodeError escapes on a bad file


        def _dump(plan, path):
            path.write_text("{")  # half a file, then a TypeError escapes
            json.dump(plan, path.open("a"))


        class Fixed:
            """Returns ``make(n_envs)`` at every step."""

            def __init__(self, make):
                self.make = make

            def act(self, obs, state):
                return self.make(len(obs))


        def _policy(make):
            return lambda **options: Fixed(make)


        def _crash(n):
            raise RuntimeError("lost the plot")


        def _unbuildable(**options):
            raise TypeError("camper() needs a hiding place to camp in")


        def _fragile(ctx):
            first = os.environ.get("ASI_BROKEN_KIT_FRAGILE")  # fails from this run index on
            if first is not None and ctx.record.run_index >= int(first):
                return 1 / 0
            return 0.0


        def _crumble(plan, p):
            raise ZeroDivisionError("the post crumbled")


        @hookimpl
        def asi_design_layout_loaders():
            return [
                Loader(name="raiser", suffixes=(".raiser",), read=_raises, description="raises ValueError"),
                Loader(name="kitjson", suffixes=(".kitjson",), read=_json, write=_dump, description="json, unguarded"),
            ]


        @hookimpl
        def asi_design_shooter_policies():
            return [
                ("scalar", _policy(lambda n: 0)),
                ("few", _policy(lambda n: np.zeros(n - 1, np.int64))),
                ("names", _policy(lambda n: ["forward"] * n)),
                ("seven", _policy(lambda n: np.full(n, 7))),
                ("half", _policy(lambda n: np.full(n, 1.5))),
                ("crash", _policy(_crash)),
                ("unbuildable", _unbuildable),
                ("turner", _policy(lambda n: np.full(n, 3, np.int64))),
                ("turner_float", _policy(lambda n: np.full(n, 3.0, np.float32))),
                ("turner_list", _policy(lambda n: [3] * n)),
            ]


        @hookimpl
        def asi_design_metrics():
            return [Metric(name="fragile", function=_fragile, description="fails when asked to")]


        @hookimpl
        def asi_design_element_types():
            return [
                ElementType(kind="crumbling_post", description="a post whose build raises", build=_crumble,
                            params=(Param(name="at", type="point", doc="centre"),),
                            blocks_sight=False)
            ]
    ''',
}


@pytest.fixture(scope="module")
def kit_site(tmp_path_factory) -> Path:
    """``asi-broken-kit`` built from its pyproject.toml and pip-installed into a fresh target."""
    site = tmp_path_factory.mktemp("broken-kit-site")
    _pip_install(_package(tmp_path_factory.mktemp("broken-kit"), BROKEN_KIT), site)
    assert (site / "asi_broken_kit-0.1.0.dist-info" / "entry_points.txt").exists()
    return site


def _forget() -> None:
    for name in [m for m in sys.modules if m.startswith("asi_broken_kit")]:
        del sys.modules[name]
    importlib.invalidate_caches()
    reset_plugins()


@pytest.fixture
def kit(kit_site, monkeypatch):
    """The kit on sys.path and plugins rediscovered; undone after."""
    monkeypatch.delenv(FRAGILE_ENV, raising=False)
    sys.path.insert(0, str(kit_site))
    _forget()
    yield kit_site
    sys.path.remove(str(kit_site))
    _forget()


@pytest.fixture
def plan_file(tmp_path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_PLAN_YAML, encoding="utf-8")
    return path


def _no_store_left(out: Path) -> None:
    assert not out.exists(), sorted(p.name for p in out.rglob("*"))


def _one_error_line(res, message: str) -> None:
    assert res.code == 3, res.err
    assert res.err_lines == [f"asi-design: error: {message}"], res.err_lines
    assert "Traceback" not in res.err


# ---------------------------------------------------------------------- shooters
BAD_ACTIONS = {
    "scalar": f"{KIT} shooter 'scalar': act() returned shape (), expected (10,)",
    "few": f"{KIT} shooter 'few': act() returned shape (9,), expected (10,)",
    "names": f"{KIT} shooter 'names': act() returned strings ('forward', ...), expected action numbers "
    f"{ACTIONS[:-1]}; asi_design.sim.ACTION_NAMES.index(name) gives the number)",
    "seven": f"{KIT} shooter 'seven': act() returned action 7 for env 0, expected {ACTIONS}",
    "half": f"{KIT} shooter 'half': act() returned 1.5 for env 0, not a whole number: actions are integers {ACTIONS}",
    "crash": f"{KIT} shooter 'crash': act() failed: RuntimeError: lost the plot",
    "unbuildable": f"{KIT} shooter 'unbuildable': factory() failed: TypeError: camper() needs a hiding place to camp in",
}


@pytest.mark.parametrize("shooter", list(BAD_ACTIONS))
def test_a_broken_shooter_is_one_line_exit_3_and_leaves_no_store(shooter, kit, run_cli, plan_file, tmp_path):
    out = tmp_path / "reports" / "small"
    res = run_cli("evaluate", plan_file, "--shooter", shooter, "--runs", "10", "--out", out, "--quiet")
    _one_error_line(res, BAD_ACTIONS[shooter])
    _no_store_left(out.parent)  # the folders it made for the store are gone too
    res = run_cli("evaluate", plan_file, "--shooter", shooter, "--runs", "10", "--out", out, "--json")
    assert res.code == 3
    assert json.loads(res.out) == {"ok": False, "error": BAD_ACTIONS[shooter], "exit_code": 3}
    _no_store_left(out)


def test_an_out_folder_that_existed_stays_and_stays_empty(kit, run_cli, plan_file, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    res = run_cli("evaluate", plan_file, "--shooter", "seven", "--runs", "10", "--out", out, "--quiet")
    _one_error_line(res, BAD_ACTIONS["seven"])
    assert out.is_dir() and list(out.iterdir()) == []


def test_compare_batch_and_simulate_refuse_a_broken_shooter_the_same_way(kit, run_cli, plan_file, tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text(SMALL_PLAN_YAML.replace("count: 10", "count: 12"), encoding="utf-8")
    out = tmp_path / "cmp"
    res = run_cli("compare", plan_file, other, "--shooter", "few", "--runs", "10", "--out", out, "--quiet")
    _one_error_line(res, BAD_ACTIONS["few"])
    _no_store_left(out)
    res = run_cli("simulate", plan_file, "--shooter", "names", "--runs", "10")
    _one_error_line(res, BAD_ACTIONS["names"])
    batch = tmp_path / "question.yaml"
    batch.write_text(
        "asi_batch: 1\nname: Question\nbase: small.yaml\nruns: 10\nvariants:\n"
        "  - name: as designed\n  - name: exit-1 blocked\n    blocked: [exit-1]\n",
        encoding="utf-8",
    )
    out = tmp_path / "batch-out"
    res = run_cli("batch", batch, "--shooter", "half", "--out", out, "--quiet")
    _one_error_line(res, BAD_ACTIONS["half"])
    _no_store_left(out)


def test_debug_shows_the_plugins_own_traceback(kit, run_cli, plan_file, tmp_path):
    res = run_cli("--debug", "simulate", plan_file, "--shooter", "crash", "--runs", "10")
    assert res.code == 3
    assert "Traceback" in res.err and 'raise RuntimeError("lost the plot")' in res.err
    assert "The above exception was the direct cause of the following exception" in res.err
    assert res.err_lines[-1] == f"asi-design: error: {BAD_ACTIONS['crash']}"


def test_a_builtin_shooter_breaking_the_rule_is_named_too(run_cli, plan_file, monkeypatch):
    monkeypatch.setattr(GreedyShooter, "act", lambda self, obs, state=None: np.full(len(obs), 7))
    res = run_cli("simulate", plan_file, "--shooter", "greedy", "--runs", "4")
    _one_error_line(res, f"built-in shooter 'greedy': act() returned action 7 for env 0, expected {ACTIONS}")


# ---------------------------------------------------------------------- the action rule
def test_the_action_rule():
    good = np.array([0, 1, 2, 3, 4], np.int64)
    assert checked_actions(good, 5) is good  # handed on as it is: no copy, no cast
    for ok in (good.astype(np.int8), good.astype(np.uint16), good.astype(np.float64), [0, 1, 2, 3, 4], (0, 1, 2, 3, 4)):
        a = checked_actions(ok, 5)
        assert a.dtype == np.int64 and a.tolist() == [0, 1, 2, 3, 4]
    refused = {
        "None, expected an integer array of shape (5,)": None,
        "shape (), expected (5,)": 3,
        "shape (4,), expected (5,)": np.zeros(4, int),
        "shape (5, 1), expected (5,)": np.zeros((5, 1), int),
        f"action -1 for env 2, expected {ACTIONS}": [0, 0, -1, 0, 0],
        f"action 5 for env 4, expected {ACTIONS}": [0, 0, 0, 0, N_ACTIONS],
        f"action 300 for env 0, expected {ACTIONS}": np.array([300, 0, 0, 0, 0], np.uint16),
        f"1.5 for env 1, not a whole number: actions are integers {ACTIONS}": [0, 1.5, 0, 0, 0],
        f"nan for env 0, not a whole number: actions are integers {ACTIONS}": [np.nan, 0, 0, 0, 0],
        f"action inf for env 3, expected {ACTIONS}": [0, 0, 0, np.inf, 0],
        f"action 7 for env 0, expected {ACTIONS}": [7.0, 0, 0, 0, 0],
        f"dtype bool, expected integers {ACTIONS}": np.ones(5, bool),
        f"dtype object, expected integers {ACTIONS}": np.array([0, None, 0, 0, 0], object),
        f"dtype complex128, expected integers {ACTIONS}": np.zeros(5, complex),
    }
    for message, actions in refused.items():
        with pytest.raises(ValueError) as ei:
            checked_actions(actions, 5)
        assert str(ei.value) == message, (actions, str(ei.value))
    with pytest.raises(ValueError, match=r"^strings \('turn_left', \.\.\.\), expected action numbers 0\.\.4"):
        checked_actions(["turn_left"] * 5, 5)
    with pytest.raises(ValueError, match=r"^list that is not an array"):
        checked_actions([[0], [1, 2], 0, 0, 0], 5)


def test_simulator_step_applies_the_rule(small_plan):
    sim = Simulator(build_world(small_plan), n_envs=2, seed=0)
    sim.reset()
    with pytest.raises(SimulationError, match=rf"^step\(\) got action 7 for env 1, expected {ACTIONS[:4]}"):
        sim.step(np.array([0, 7]))
    with pytest.raises(SimulationError, match=r"^step\(\) got shape \(1,\), expected \(2,\)$"):
        sim.step(np.array([0]))
    sim.step(np.array([0, 3]))


def test_run_episodes_names_a_shooter_it_was_handed(small_plan):
    class Lazy:
        def act(self, obs, state):
            return None

    world = build_world(small_plan)
    with pytest.raises(PluginError, match=r"^shooter Lazy: act\(\) returned None, expected an integer array"):
        run_episodes(world, Lazy(), n_runs=2, seed=0)
    with pytest.raises(PluginError, match=r"^mine: act\(\) returned None"):
        run_episodes(world, Lazy(), n_runs=2, seed=0, label="mine")
    with pytest.raises(PluginError, match=r"^shooter object: object has no act\(obs, state\) method$"):
        run_episodes(world, object(), n_runs=2, seed=0)


def _manual_records(world, shooter, *, n_runs: int, seed: int) -> list[dict]:
    """The run loop as it was before the boundary check: actions cast to int64, nothing refused."""
    sim = Simulator(world, config=SimConfig(), n_envs=n_runs, seed=seed, max_episodes=n_runs)
    obs = sim.reset()
    records = []
    while sim.alive.any():
        obs, *_ = sim._advance(np.asarray(shooter.act(obs, sim.policy_state)).astype(np.int64))
        records.extend(sim.pop_records())
    return [r.to_dict() for r in sorted(records, key=lambda r: r.run_index)]


def test_a_builtin_shooter_is_untouched_by_the_check(small_plan):
    world = build_world(small_plan)
    for name in ("greedy", "random"):
        checked = [r.to_dict() for r in run_episodes(world, get_shooter(name), n_runs=12, seed=5)]
        assert checked == _manual_records(world, get_shooter(name), n_runs=12, seed=5), name
    assert shooter_label("greedy") == "built-in shooter 'greedy'"


def test_whole_floats_and_lists_are_the_same_actions(kit, run_cli, plan_file):
    def per_run(shooter: str, *before: str) -> list:
        res = run_cli(*before, "simulate", plan_file, "--shooter", shooter, "--runs", "6", "--json")
        assert res.code == 0, res.err
        return json.loads(res.out)["per_run"]

    turner = per_run("turner")
    assert per_run("turner_float") == turner and per_run("turner_list") == turner
    # an installed broken plugin changes nothing for the built-ins
    assert per_run("greedy") == per_run("greedy", "--disable-plugin", "broken_kit")


# ---------------------------------------------------------------------- loaders
def test_a_loader_raising_valueerror_is_one_line_exit_3(kit, run_cli, tmp_path):
    plan = tmp_path / "hall.raiser"
    plan.write_text("anything", encoding="utf-8")
    message = f"{KIT} loader 'raiser': read() failed on {plan}: ValueError: no walls in this file"
    _one_error_line(run_cli("validate", plan), message)
    out = tmp_path / "out"
    res = run_cli("evaluate", plan, "--shooter", "greedy", "--runs", "10", "--out", out, "--json")
    assert res.code == 3 and json.loads(res.out) == {"ok": False, "error": message, "exit_code": 3}
    _no_store_left(out)


def test_a_loader_letting_jsondecodeerror_escape_is_one_line_exit_3(kit, run_cli, tmp_path):
    plan = tmp_path / "hall.kitjson"
    plan.write_text("{not json", encoding="utf-8")
    message = (
        f"{KIT} loader 'kitjson': read() failed on {plan}: JSONDecodeError: "
        "Expecting property name enclosed in double quotes: line 1 column 2 (char 1)"
    )
    _one_error_line(run_cli("validate", plan), message)
    res = run_cli("validate", plan, "--json")
    assert res.code == 3 and json.loads(res.out) == {"ok": False, "error": message, "exit_code": 3}
    out = tmp_path / "out"
    _one_error_line(run_cli("evaluate", plan, "--runs", "10", "--out", out, "--quiet"), message)
    _no_store_left(out)
    res = run_cli("--debug", "validate", plan)
    assert "json.decoder.JSONDecodeError" in res.err and "direct cause" in res.err
    plan.write_text('{"name": "a dict, not a plan"}', encoding="utf-8")
    _one_error_line(
        run_cli("validate", plan), f"{KIT} loader 'kitjson': read() returned dict for {plan}, not a FloorPlan"
    )


def test_a_disabled_plugins_loader_is_named_when_its_suffix_is_asked_for(kit, run_cli, tmp_path):
    plan = tmp_path / "hall.kitjson"
    plan.write_text("{}", encoding="utf-8")
    res = run_cli("--disable-plugin", "broken_kit", "validate", plan)
    assert res.code != 0 and len(res.err_lines) == 1
    assert "unknown plan format '.kitjson'" in res.err
    assert f"it is provided by {KIT}, which is disabled for this command" in res.err
    other = tmp_path / "hall.nosuchformat"
    other.write_text("{}", encoding="utf-8")
    res = run_cli("--disable-plugin", "broken_kit", "validate", other)
    assert res.code != 0 and "unknown plan format '.nosuchformat'" in res.err and "which is disabled" not in res.err


# ---------------------------------------------------------------------- metrics and elements
def test_a_failing_metric_is_one_line_and_a_store_with_runs_is_kept(kit, run_cli, plan_file, tmp_path, monkeypatch):
    from asi_design.runs.store import RunStore

    monkeypatch.setenv(FRAGILE_ENV, "0")
    out = tmp_path / "out"
    message = f"{KIT} metric 'fragile' failed on run 0: ZeroDivisionError: division by zero"
    _one_error_line(run_cli("evaluate", plan_file, "--shooter", "greedy", "--runs", "10", "--out", out), message)
    _no_store_left(out)
    # the first block is stored, the second fails: the store keeps its runs for the same command to resume
    monkeypatch.setenv(FRAGILE_ENV, "5")
    command = ("evaluate", plan_file, "--shooter", "greedy", "--runs", "10", "--block", "5", "--out", out, "--quiet")
    _one_error_line(run_cli(*command), message.replace("run 0", "run 5"))
    with RunStore(out / "runs.sqlite", create=False) as store:
        assert store.count() == 5
    monkeypatch.delenv(FRAGILE_ENV)
    res = run_cli(*command)
    assert res.code == 0, res.err
    assert (out / "report.html").exists()
    with RunStore(out / "runs.sqlite", create=False) as store:
        assert store.count() == 10


def test_a_failing_element_names_its_plugin(kit, run_cli, plan_file, tmp_path):
    posts = tmp_path / "posts.yaml"
    posts.write_text(SMALL_PLAN_YAML + "elements: [{kind: crumbling_post, at: [5, 5]}]\n", encoding="utf-8")
    why = f"{KIT} design element 'crumbling_post' failed: ZeroDivisionError: the post crumbled"
    res = run_cli("validate", posts, "--json")
    assert res.code == 3  # a design element whose own code fails is the plugin's fault: exit 3, in validate too
    (issue,) = [i for i in json.loads(res.out)["issues"] if i["code"] == "D104"]
    assert issue["where"] == "elements[0]" and issue["message"] == why
    out = tmp_path / "out"
    res = run_cli("evaluate", posts, "--shooter", "greedy", "--runs", "10", "--out", out, "--quiet")
    # running it is refused as the plugin's fault, not the plan's: exit 3, as for a broken shooter
    assert res.code == 3 and res.err_lines == [f"asi-design: error: {posts}: elements[0]: {why}"], res.err_lines
    _no_store_left(out)


def test_a_loader_whose_writer_raises_leaves_no_file(kit, run_cli, plan_file, tmp_path):
    dst = tmp_path / "out.kitjson"
    res = run_cli("convert", plan_file, dst)
    _one_error_line(
        res,
        f"{KIT} loader 'kitjson': write() failed on {dst}: TypeError: Object of type FloorPlan is not JSON serializable",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.yaml"]  # neither the file nor its temporary


def test_an_item_that_trips_the_stages_own_check_is_refused_alone(tmp_path, capsys):
    code = {
        "asi_odd_loader": """
        from asi_design.io.registry import Loader
        from asi_design.plugins.hookspecs import hookimpl

        @hookimpl
        def asi_design_layout_loaders():
            return [Loader(name="odd", suffixes=None, read=lambda p: None)]
    """
    }
    site = _fake_dist(tmp_path / "site", "odd-loader", {"odd": "asi_odd_loader"}, code)
    sys.path.insert(0, str(site))
    reset_plugins()
    try:
        assert "odd" not in LOADERS  # refused, and the registry still answers
        (info,) = [i for i in plugin_infos() if i.name == "odd"]
        problem = "asi_design_layout_loaders() item refused: TypeError: 'NoneType' object is not iterable"
        assert info.status == "ok" and info.problems == (problem,)
        assert f"plugin 'odd' (odd-loader 0.1): {problem}" in capsys.readouterr().err
    finally:
        sys.path.remove(str(site))
        sys.modules.pop("asi_odd_loader", None)
        importlib.invalidate_caches()
        reset_plugins()
