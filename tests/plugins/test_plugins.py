"""Plugin discovery: built-ins and third parties through entry points, failures kept narrow.

Third-party plugins here are real distributions: the example ``examples/plugin_bollards`` and
two packages written by the tests (each with its own ``pyproject.toml``) are built and
installed with pip, offline, into temporary target directories that are put on ``sys.path``
(or ``PYTHONPATH``), so the shared environment is never changed. Broken plugins are tiny
distributions (a ``.dist-info`` with ``entry_points.txt`` and a module) written to a temporary
directory.
"""

from __future__ import annotations

import csv
import importlib
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from asi_design.core.errors import PlanError, UnknownNameError
from asi_design.elements.apply import apply_elements
from asi_design.elements.registry import ELEMENT_TYPES, get_element_type
from asi_design.io.registry import LOADERS, load_plan
from asi_design.plan.floorplan import ElementSpec
from asi_design.plugins import manager
from asi_design.plugins.manager import BUILTIN_ENTRY_POINT, DISABLE_ENV, plugin_infos, reset_plugins
from asi_design.runs.metrics import METRICS
from asi_design.shooters.registry import SHOOTERS, get_shooter
from asi_design.testing import reference_plan
from asi_design.world.raster import GridFrame, cells_touched, rasterize

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "plugin_bollards"
BUILTIN_KINDS = {"wing_wall", "lockable_room", "glazed_partition", "corridor_bend"}
SIGHT = {"exposure_s", "exposure_per_occupant_s", "visible_area_m2"}


# ---------------------------------------------------------------------- fixtures
def _pip_install(src: Path, site: Path) -> None:
    """``pip install --target site src``: no network, no build isolation, no dependencies."""
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INPUT": "1"}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--target",
            str(site),
            str(src),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="module")
def bollard_site(tmp_path_factory) -> Path:
    """The bollard example pip-installed into a fresh target."""
    src = tmp_path_factory.mktemp("src") / "plugin_bollards"
    shutil.copytree(EXAMPLE, src, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    site = tmp_path_factory.mktemp("site")
    _pip_install(src, site)
    assert (site / "asi_design_bollards-0.1.0.dist-info" / "entry_points.txt").exists()
    return site


def _forget_modules(prefixes: tuple[str, ...]) -> None:
    for name in [m for m in sys.modules if m.startswith(prefixes)]:
        del sys.modules[name]


@pytest.fixture
def on_path():
    """``on_path(dir, *module_prefixes)``: put ``dir`` on sys.path and rediscover plugins; undone after."""
    added: list[tuple[str, tuple[str, ...]]] = []

    def add(path: Path, *prefixes: str) -> None:
        sys.path.insert(0, str(path))
        added.append((str(path), prefixes))
        _forget_modules(prefixes)
        importlib.invalidate_caches()
        reset_plugins()

    yield add
    for path, prefixes in added:
        sys.path.remove(path)
        _forget_modules(prefixes)
    importlib.invalidate_caches()
    reset_plugins()


def _fake_dist(site: Path, dist: str, entry_points: dict[str, str], modules: dict[str, str]) -> Path:
    """A minimal installed distribution: METADATA, entry_points.txt and top-level modules."""
    info = site / f"{dist.replace('-', '_')}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n", encoding="utf-8")
    eps = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[asi_design]\n{eps}\n", encoding="utf-8")
    for name, code in modules.items():
        (site / f"{name}.py").write_text(textwrap.dedent(code), encoding="utf-8")
    return site


def _infos() -> dict:
    for registry in (ELEMENT_TYPES, LOADERS, METRICS, SHOOTERS):
        len(registry)  # each stage asks its hook
    return {i.name: i for i in plugin_infos()}


# ---------------------------------------------------------------------- built-ins
def test_builtins_come_through_their_entry_point():
    builtin = _infos()[BUILTIN_ENTRY_POINT]
    assert builtin.status == "ok" and builtin.dist == "asi-design" and builtin.problems == ()
    assert {n for t, n in builtin.provides if t == "element"} == BUILTIN_KINDS
    assert {n for t, n in builtin.provides if t == "metric"} == SIGHT
    assert set(ELEMENT_TYPES) >= BUILTIN_KINDS
    assert ELEMENT_TYPES.provider("wing_wall").name == BUILTIN_ENTRY_POINT
    assert SHOOTERS.provider("greedy") is None  # the stage's own, not a plugin's


def test_builtins_load_directly_when_distribution_metadata_is_missing(monkeypatch):
    monkeypatch.setattr(manager, "_entry_points", list)
    reset_plugins()
    try:
        (info,) = plugin_infos()
        assert (info.name, info.status, info.dist) == (BUILTIN_ENTRY_POINT, "ok", "asi-design")
        assert set(ELEMENT_TYPES) == BUILTIN_KINDS
    finally:
        monkeypatch.undo()
        reset_plugins()


def test_unknown_kind_suggests_the_close_one():
    with pytest.raises(
        UnknownNameError, match=r"unknown design element kind 'wingwall' \(did you mean 'wing_wall'\?\)$"
    ):
        get_element_type("wingwall")


def test_show_prints_the_whole_doc(run_cli):
    res = run_cli("plugins", "show", "wing_wall")
    assert res.code == 0
    first_paragraph = get_element_type("wing_wall").doc.strip().split("\n\n")[0].splitlines()[0]
    assert first_paragraph in res.out and "elements:" in res.out  # the first paragraph and the example
    assert "anchor        str              default \"start\", one of 'start', 'center'" in res.out


# ---------------------------------------------------------------------- the example plugin
def test_example_plugin_is_found_through_its_entry_point(bollard_site, on_path):
    on_path(bollard_site, "asi_design_bollards")
    info = ELEMENT_TYPES.provider("bollard_row")
    assert info is not None
    assert (info.name, info.value, info.dist, info.version, info.status) == (
        "bollards",
        "asi_design_bollards",
        "asi-design-bollards",
        "0.1.0",
        "ok",
    )
    assert str(bollard_site) in get_element_type("bollard_row").build.__code__.co_filename
    assert set(ELEMENT_TYPES) == BUILTIN_KINDS | {"bollard_row"}


def test_example_element_resolves_from_a_spec_and_changes_the_grid_as_declared(bollard_site, on_path):
    on_path(bollard_site, "asi_design_bollards")
    base = reference_plan()
    spec = ElementSpec(kind="bollard_row", params={"start": [3, 6], "end": [9, 6], "spacing": 2.0, "diameter": 0.4})
    plan = apply_elements(base.replace(elements=(spec,)))
    posts = plan.obstacles[-1]
    assert posts.kind == "bollard" and len(posts.area.geoms) == 4
    g0, g1 = rasterize(base), rasterize(plan)
    cells = cells_touched(posts.area, GridFrame(g1.origin, g1.cell, g1.shape))
    assert 4 * 4 <= cells.sum() <= 4 * 9  # a 0.4 m disc touches 4 to 9 cells of 0.25 m
    assert g1.blocks_shooter[cells].all() and g1.blocks_occupants[cells].all()
    assert not g0.blocks_occupants[cells].any()
    assert (g1.blocks_sight == g0.blocks_sight).all()  # a bollard never blocks sight
    changed = g1.blocks_occupants != g0.blocks_occupants
    assert changed.sum() == cells.sum()


def test_example_bad_parameter_names_its_key(bollard_site, on_path):
    on_path(bollard_site, "asi_design_bollards")
    spec = ElementSpec(kind="bollard_row", params={"start": [3, 6], "end": [9, 6], "spacing": 0.1})
    with pytest.raises(PlanError, match=r"elements\[0\]\.spacing: must be >= 0\.3 \(got 0\.1\)"):
        apply_elements(reference_plan().replace(elements=(spec,)))


def test_example_shows_in_the_cli(bollard_site, on_path, run_cli):
    on_path(bollard_site, "asi_design_bollards")
    res = run_cli("plugins", "list")
    assert res.code == 0
    row = next(ln for ln in res.out.splitlines() if ln.startswith("bollard_row"))
    assert row.split() == ["bollard_row", "element", "asi-design-bollards", "0.1.0", "ok"]
    res = run_cli("plugins", "show", "bollard_row")
    assert res.code == 0
    assert "blocks shooter: yes   blocks occupants: yes   blocks sight: no" in res.out
    assert "spacing       float [m]        default 1.5, 0.3 .. 10" in res.out


def test_example_plugins_own_tests_pass_against_the_install(bollard_site, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(bollard_site), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests")],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 passed" in proc.stdout


def test_a_plugin_is_switched_off_for_one_command(bollard_site, on_path, run_cli, tmp_path, monkeypatch):
    on_path(bollard_site, "asi_design_bollards")
    plan = tmp_path / "posts.yaml"
    plan.write_text(
        textwrap.dedent("""\
        asi_layout: 1
        name: Posts
        footprint: {outline: [[0, 0], [20, 0], [20, 10], [0, 10]]}
        exits: [{id: entrance, role: main_entrance, at: [0, 5], width: 2.0}, {id: exit-1, at: [15, 0], width: 1.0}]
        shooter_spawn: {center: [3, 5], size: [4, 4]}
        occupants: {count: 10}
        elements: [{kind: bollard_row, start: [8, 2], end: [8, 8]}]
    """),
        encoding="utf-8",
    )
    ok = run_cli("simulate", plan, "--shooter", "greedy", "--runs", "2", "--json")
    assert ok.code == 0, ok.err
    off = run_cli("--disable-plugin", "bollards", "simulate", plan, "--shooter", "greedy", "--runs", "2")
    assert off.code == 2 and len(off.err_lines) == 1
    assert "unknown design element kind 'bollard_row'" in off.err
    assert (
        "it is provided by plugin 'bollards' (asi-design-bollards 0.1.0), which is disabled for this command" in off.err
    )
    # a typo of a built-in kind does not blame the disabled plugin, which never provided it
    plan_typo = tmp_path / "typo.yaml"
    plan_typo.write_text(plan.read_text(encoding="utf-8").replace("bollard_row", "wing_wal"), encoding="utf-8")
    typo = run_cli("--disable-plugin", "bollards", "simulate", plan_typo, "--shooter", "greedy", "--runs", "2")
    assert typo.code == 2 and "did you mean 'wing_wall'?" in typo.err and "bollards" not in typo.err
    listed = run_cli("--disable-plugin", "bollards", "plugins", "list")
    row = next(ln for ln in listed.out.splitlines() if ln.startswith("bollards"))
    assert row.split()[1:5] == ["-", "asi-design-bollards", "0.1.0", "disabled"]
    assert run_cli("simulate", plan, "--shooter", "greedy", "--runs", "2").code == 0  # the next command has it again
    # the environment variable does the same, and a misspelled name gets "did you mean"
    monkeypatch.setenv(DISABLE_ENV, "bolards")
    reset_plugins()
    res = run_cli("plugins", "list")
    assert "--disable-plugin bolards: no plugin of that name is installed (did you mean 'bollards'?)" in res.err
    monkeypatch.setenv(DISABLE_ENV, "bollards")
    reset_plugins()
    assert "bollard_row" not in ELEMENT_TYPES and set(ELEMENT_TYPES) == BUILTIN_KINDS
    monkeypatch.delenv(DISABLE_ENV)
    reset_plugins()
    assert "bollard_row" in ELEMENT_TYPES


# ---------------------------------------------------------------------- failures, kept narrow
BROKEN_MODULES = {
    "asi_broken_import": "raise RuntimeError('boom at import')\n",
    "asi_broken_hook": """
        from asi_design.plugins.hookspecs import hookimpl

        @hookimpl
        def asi_design_element_types():
            raise ValueError('boom in hook')
    """,
    "asi_broken_return": """
        from asi_design.plugins.hookspecs import hookimpl

        @hookimpl
        def asi_design_element_types():
            return ['not an element type']
    """,
    "asi_broken_dupe": """
        from asi_design.plugins.hookspecs import hookimpl
        from asi_design_plugins.wing_wall import WING_WALL

        @hookimpl
        def asi_design_element_types():
            return [WING_WALL]
    """,
    "asi_broken_spec": """
        from asi_design.plugins.hookspecs import hookimpl

        @hookimpl
        def asi_design_element_type():  # a hook that does not exist
            return []
    """,
    "asi_broken_args": """
        from asi_design.plugins.hookspecs import hookimpl

        @hookimpl
        def asi_design_metrics(plan):  # the hook takes no arguments
            return []
    """,
}
BROKEN_EPS = {
    "explodes": "asi_broken_import",
    "hookfail": "asi_broken_hook",
    "badreturn": "asi_broken_return",
    "dupe": "asi_broken_dupe",
    "typo": "asi_broken_spec",
    "badargs": "asi_broken_args",
}


@pytest.fixture
def broken_site(tmp_path: Path) -> Path:
    return _fake_dist(tmp_path / "broken", "broken-plugins", BROKEN_EPS, BROKEN_MODULES)


def test_failures_are_recorded_narrowly_and_warned_once(broken_site, on_path, capsys):
    on_path(broken_site, "asi_broken_")
    infos = _infos()
    err = capsys.readouterr().err
    broken = {
        "explodes": "RuntimeError: boom at import",
        "badargs": "PluginValidationError: Plugin 'badargs' for hook 'asi_design_metrics': Argument(s) {'plan'} are "
        "declared in the hookimpl but cannot be found in the hookspec (definition: asi_design_metrics(plan))",
    }
    for name, text in broken.items():
        assert infos[name].status == "broken" and infos[name].error == text, (name, infos[name].error)
        assert err.count(f"plugin {name!r} (broken-plugins 0.1) is broken and was skipped") == 1
    problems = {
        "hookfail": "asi_design_element_types() failed and provides nothing: ValueError: boom in hook",
        "badreturn": "asi_design_element_types() item refused: str is not an asi_design.elements.ElementType",
        "dupe": f"element 'wing_wall' is already provided by plugin {BUILTIN_ENTRY_POINT!r} (asi-design "
        f"{infos[BUILTIN_ENTRY_POINT].version}); this plugin's element 'wing_wall' is ignored",
        "typo": "implements 'asi_design_element_type', which is no asi-design hook (did you mean "
        "'asi_design_element_types'?); it is never called",
    }
    for name, text in problems.items():
        info = infos[name]
        assert info.status == "ok" and info.problems == (text,), (name, info.problems)
        assert info.dist == "broken-plugins" and info.version == "0.1"
        assert err.count(f"plugin {name!r} (broken-plugins 0.1): {text}") == 1
    assert infos[BUILTIN_ENTRY_POINT].status == "ok" and infos[BUILTIN_ENTRY_POINT].problems == ()
    assert set(ELEMENT_TYPES) == BUILTIN_KINDS
    assert ELEMENT_TYPES.provider("wing_wall").name == BUILTIN_ENTRY_POINT
    _infos()
    assert capsys.readouterr().err == ""  # warned once, not on every use


def test_a_missing_kind_names_the_plugins_that_might_have_provided_it(broken_site, on_path):
    on_path(broken_site, "asi_broken_")
    plan = reference_plan().replace(elements=(ElementSpec(kind="bollard_row", params={}),), source="p.yaml")
    with pytest.raises(PlanError) as ei:
        apply_elements(plan)
    msg = str(ei.value)
    assert msg.startswith("p.yaml: elements[0].kind: unknown design element kind 'bollard_row'")
    assert "plugin 'explodes' (broken-plugins 0.1) failed to load: RuntimeError: boom at import" in msg
    assert "plugin 'hookfail' (broken-plugins 0.1): asi_design_element_types() failed" in msg
    assert "badargs" in msg and "dupe" not in msg and "\n" not in msg  # only plugins that could have


def test_broken_plugins_show_in_list_and_leave_other_commands_working(broken_site, on_path, run_cli, small_yaml):
    on_path(broken_site, "asi_broken_")
    res = run_cli("plugins", "list")
    assert res.code == 0
    explodes = next(ln for ln in res.out.splitlines() if ln.startswith("explodes"))
    assert explodes.split()[:5] == ["explodes", "-", "broken-plugins", "0.1", "broken:"]
    assert "RuntimeError: boom at import" in explodes
    dupe = next(ln for ln in res.out.splitlines() if ln.startswith("dupe"))
    assert "problem: element 'wing_wall' is already provided by plugin 'builtin_elements'" in dupe
    assert "2 plugins failed to load and were skipped." in res.out
    assert run_cli("validate", str(small_yaml)).code == 0
    spec = ElementSpec(kind="wing_wall", params={"at": [6, 9], "length": 2.0, "angle": 0})
    plan = apply_elements(reference_plan().replace(elements=(spec,)))
    assert np.isclose(plan.obstacles[-1].area.area, 2.0 * 0.15)
    unknown = run_cli("validate", str(small_yaml.with_suffix(".dwg")))
    assert unknown.code == 2 and "unknown plan format '.dwg'" in unknown.err


def test_broken_plugins_in_a_real_process_warn_once_each_and_exit_zero(broken_site, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(broken_site), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-m", "asi_design", "plugins", "list", "--json"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)
    status = {(r["name"], r["status"]) for r in rows}
    assert ("explodes", "broken") in status and ("wing_wall", "ok") in status and ("typo", "problem") in status
    warnings = [ln for ln in proc.stderr.splitlines() if "warning: plugin" in ln]
    assert len(warnings) == 6 and "Traceback" not in proc.stderr


# ---------------------------------------------------------------------- other hooks
LOADER_PLUGIN = {
    "asi_points_plugin": """
        import json
        import shapely
        from asi_design.plan.floorplan import FloorPlan, Exit
        from asi_design.plugins.hookspecs import hookimpl
        from asi_design.io.registry import Loader
        from asi_design.runs.metrics import Metric

        def _read(path):
            d = json.loads(path.read_text())
            return FloorPlan(name=d["name"], outline=shapely.box(0, 0, d["w"], d["h"]),
                             exits=(Exit(id="entrance", role="main_entrance", at=(0, d["h"] / 2), width=2.0),))

        def harmed_share(ctx):
            return ctx.record.harmed / ctx.record.occupants

        def still(**options):
            "a shooter that never moves"
            return ("still", options)

        @hookimpl
        def asi_design_layout_loaders():
            return [Loader(name="boxjson", suffixes=(".boxjson",), read=_read, description="a box from JSON")]

        @hookimpl
        def asi_design_metrics():
            return [Metric(name="harmed_share", function=harmed_share, description="harmed / occupants", unit="1"),
                    ("evacuated_count", lambda ctx: float(ctx.record.evacuated))]

        @hookimpl
        def asi_design_shooter_policies():
            return [("still", still)]
    """,
}


def test_loader_metric_and_shooter_hooks_fill_their_registries(tmp_path, on_path, run_cli):
    on_path(
        _fake_dist(tmp_path / "site", "points-plugin", {"points": "asi_points_plugin"}, LOADER_PLUGIN),
        "asi_points_plugin",
    )
    f = tmp_path / "hall.boxjson"
    f.write_text('{"name": "Hall", "w": 12, "h": 8}', encoding="utf-8")
    plan = load_plan(f)  # the suffix is unknown to the built-ins: plugins are asked here
    assert plan.name == "Hall" and plan.area == 96.0
    assert "boxjson" in LOADERS
    ctx = SimpleNamespace(record=SimpleNamespace(harmed=30, occupants=120, evacuated=7))
    m = METRICS.get("harmed_share")
    assert m.function(ctx) == 0.25 and m.unit == "1"
    assert METRICS.get("evacuated_count").function(ctx) == 7.0
    assert get_shooter("still", speed=1) == ("still", {"speed": 1})
    res = run_cli("plugins", "list")
    kinds = {ln.split()[0]: ln.split()[1] for ln in res.out.splitlines()[1:] if ln.strip()}
    assert kinds["boxjson"] == "loader" and kinds["harmed_share"] == "metric" and kinds["still"] == "shooter"
    res = run_cli("plugins", "show", "boxjson")
    assert "suffixes: .boxjson   writes: no" in res.out
    reset_plugins()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(manager, "_entry_points", list)
        assert "boxjson" not in LOADERS and "still" not in SHOOTERS  # reset takes them out again
        assert "greedy" in SHOOTERS
    reset_plugins()


def test_a_plugin_cannot_replace_a_builtin_shooter_but_keeps_its_other_items(tmp_path, on_path):
    code = {
        "asi_greedy_thief": """
        from asi_design.plugins.hookspecs import hookimpl

        @hookimpl
        def asi_design_shooter_policies():
            return [("greedy", lambda **kw: None), ("lazy", lambda **kw: "lazy")]
    """
    }
    on_path(
        _fake_dist(tmp_path / "site", "greedy-thief", {"greedy_thief": "asi_greedy_thief"}, code), "asi_greedy_thief"
    )
    info = _infos()["greedy_thief"]
    assert info.status == "ok" and info.provides == (("shooter", "lazy"),)
    assert info.problems == (
        "shooter 'greedy' is already provided by asi-design itself; this plugin's shooter 'greedy' is ignored",
    )
    assert SHOOTERS.get("greedy").__name__ == "GreedyShooter" and get_shooter("lazy") == "lazy"


def test_a_plugin_cannot_take_a_builtin_suffix(tmp_path, on_path):
    code = {
        "asi_yaml_thief": """
        from asi_design.plugins.hookspecs import hookimpl
        from asi_design.io.registry import Loader

        @hookimpl
        def asi_design_layout_loaders():
            return [Loader(name="myyaml", suffixes=(".yaml",), read=lambda p: None)]
    """
    }
    on_path(_fake_dist(tmp_path / "site", "yaml-thief", {"thief": "asi_yaml_thief"}, code), "asi_yaml_thief")
    info = _infos()["thief"]
    assert info.problems == (
        "asi_design_layout_loaders() item refused: loader 'myyaml' claims built-in suffix '.yaml'",
    )
    assert "myyaml" not in LOADERS


def test_show_unknown_name_suggests(run_cli):
    res = run_cli("plugins", "show", "glazed_partiton")
    assert res.code == 2
    assert res.err_lines == [
        "asi-design: error: no plugin provides anything named 'glazed_partiton' (did you mean 'glazed_partition'?)"
    ]


# ---------------------------------------------------------------------- a stranger's plugin packages
ENTRANCE_KIT = {
    "pyproject.toml": """
        [build-system]
        requires = ["setuptools>=68"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "asi-design-entrance-kit"
        version = "0.1.0"
        dependencies = ["asi-design"]

        [project.entry-points.asi_design]
        entrance_kit = "asi_entrance_kit"

        [tool.setuptools]
        packages = ["asi_entrance_kit"]
    """,
    "asi_entrance_kit/__init__.py": '''
        """Planters and privacy screens for lobbies, and who is harmed near the entrance."""

        import numpy as np
        from shapely.geometry import LineString, Point

        from asi_design.elements.types import ElementResult, ElementType, Param
        from asi_design.plan.floorplan import Obstacle
        from asi_design.plugins.hookspecs import hookimpl
        from asi_design.runs.metrics import Metric

        def _planter(plan, p):
            disc = Point(p["at"]).buffer(p["diameter"] / 2)
            return ElementResult(obstacles=(Obstacle(area=disc, kind="planter", blocks_shooter=True,
                                                     blocks_occupants=True, blocks_sight=False),))

        def _screen(plan, p):
            band = LineString(p["path"]).buffer(0.03, cap_style="flat")
            return ElementResult(obstacles=(Obstacle(area=band, kind="screen", blocks_shooter=False,
                                                     blocks_occupants=False, blocks_sight=True),))

        PLANTER = ElementType(kind="planter", description="a round planter", build=_planter,
                              params=(Param(name="at", type="point", doc="centre"),
                                      Param(name="diameter", default=1.0, min=0.2, max=3.0, doc="across")),
                              blocks_shooter=True, blocks_occupants=True, blocks_sight=False)
        SCREEN = ElementType(kind="privacy_screen", description="a screen you cannot see through",
                             build=_screen, params=(Param(name="path", type="polyline", doc="where it stands"),),
                             blocks_shooter=False, blocks_occupants=False, blocks_sight=True)

        def harmed_near_entrance(ctx):
            """Occupants harmed within 30 m walking distance of the main entrance."""
            g = ctx.nav.goal_names.index(ctx.plan.entrance.id)
            dist = ctx.nav.dist[g]
            near = 0
            for x, y in ctx.record.harm_positions:
                r, c = (int(v) for v in ctx.grid.world_to_cell(np.array([x, y])))
                near += bool(dist[r, c] <= 30.0)
            return float(near)

        @hookimpl
        def asi_design_element_types():
            return [PLANTER, SCREEN]

        @hookimpl
        def asi_design_metrics():
            return [Metric(name="harmed_near_entrance", function=harmed_near_entrance, label="harmed near entrance",
                           unit="occupants", description="occupants harmed within 30 m walk of the main entrance")]
    ''',
}
KIT_COPY = {
    "pyproject.toml": """
        [build-system]
        requires = ["setuptools>=68"]
        build-backend = "setuptools.build_meta"

        [project]
        name = "asi-design-kit-copy"
        version = "0.2.0"
        dependencies = ["asi-design"]

        [project.entry-points.asi_design]
        kit_copy = "asi_kit_copy"

        [tool.setuptools]
        packages = ["asi_kit_copy"]
    """,
    "asi_kit_copy/__init__.py": '''
        """Another planter (a name already taken) and a kiosk."""

        from shapely.geometry import Point, box

        from asi_design.elements.types import ElementResult, ElementType, Param
        from asi_design.plan.floorplan import Obstacle
        from asi_design.plugins.hookspecs import hookimpl

        def _square(kind):
            def build(plan, p):
                x, y = p["at"]
                return ElementResult(obstacles=(Obstacle(area=box(x - 0.5, y - 0.5, x + 0.5, y + 0.5), kind=kind),))
            return build

        @hookimpl
        def asi_design_element_types():
            at = (Param(name="at", type="point", doc="centre"),)
            return [ElementType(kind="planter", description="a square planter", build=_square("planter"), params=at),
                    ElementType(kind="kiosk", description="a ticket kiosk", build=_square("kiosk"), params=at)]
    ''',
}


def _package(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip(), encoding="utf-8")
    return root


@pytest.fixture(scope="module")
def stranger_site(tmp_path_factory) -> Path:
    """Both packages, built from their own pyproject.toml and pip-installed into one target."""
    site = tmp_path_factory.mktemp("stranger-site")
    for name, files in (("entrance-kit", ENTRANCE_KIT), ("kit-copy", KIT_COPY)):
        _pip_install(_package(tmp_path_factory.mktemp(name), files), site)
    return site


@pytest.mark.slow
def test_a_strangers_element_and_plan_aware_metric_reach_every_output(
    stranger_site, on_path, run_cli, small_yaml, tmp_path, capsys
):
    on_path(stranger_site, "asi_entrance_kit", "asi_kit_copy")
    # the duplicate name is refused on its own, with a warning naming both providers
    infos = _infos()
    err = capsys.readouterr().err
    refusal = (
        "element 'planter' is already provided by plugin 'entrance_kit' (asi-design-entrance-kit 0.1.0); "
        "this plugin's element 'planter' is ignored"
    )
    assert infos["kit_copy"].problems == (refusal,)
    assert f"plugin 'kit_copy' (asi-design-kit-copy 0.2.0): {refusal}" in err
    assert ELEMENT_TYPES.provider("planter").name == "entrance_kit"
    assert ELEMENT_TYPES.provider("privacy_screen").name == "entrance_kit"
    assert ELEMENT_TYPES.provider("kiosk").name == "kit_copy"  # the rest of the losing plugin stays usable
    plan = apply_elements(
        reference_plan().replace(
            elements=(
                ElementSpec(kind="privacy_screen", params={"path": [[6, 2], [6, 8]]}),
                ElementSpec(kind="planter", params={"at": [10, 5]}),
                ElementSpec(kind="kiosk", params={"at": [14, 5]}),
            )
        )
    )
    assert [o.kind for o in plan.obstacles[-3:]] == ["screen", "planter", "kiosk"]
    assert plan.obstacles[-2].area.geom_type == "Polygon" and plan.obstacles[-2].area.area > 0.7  # the round one

    # a plan with the stranger's element, compared with the plain one
    screened = tmp_path / "screened.yaml"
    screened.write_text(
        small_yaml.read_text() + "elements:\n  - {kind: privacy_screen, path: [[9, 1], [9, 4]]}\n"
        "  - {kind: planter, at: [5, 7], diameter: 1.2}\n",
        encoding="utf-8",
    )
    out = tmp_path / "cmp"
    res = run_cli(
        "compare", small_yaml, screened, "--runs", "12", "--shooter", "greedy", "--out", out, "--quiet", "--independent"
    )
    assert res.code == 0, res.err
    header, *rows = list(csv.reader((out / "runs.csv").open(encoding="utf-8")))
    assert "harmed_near_entrance" in header and set(header) >= SIGHT
    col = header.index("harmed_near_entrance")
    near = [float(r[col]) for r in rows]
    harmed = [int(r[header.index("harmed")]) for r in rows]
    assert len(near) == 24 and all(0 <= n <= h for n, h in zip(near, harmed)) and sum(near) > 0
    res_json = json.loads((out / "results.json").read_text())
    for v in res_json["variants"]:
        s = v["metrics"]["harmed_near_entrance"]
        mine = [n for n, r in zip(near, rows) if r[0] == v["name"]]
        assert (
            s["n"] == 12
            and s["mean"] == pytest.approx(np.mean(mine))
            and v["units"]["harmed_near_entrance"] == "occupants"
        )
    anova = res_json["comparison"]["harmed_near_entrance"]["anova"]
    assert anova["df"] == [1, 22] and np.isfinite(anova["F"]) and len(anova["tukey"]) == 1
    md = (out / "report.md").read_text()
    assert f"| harmed near entrance (occupants) | {anova['text']} |" in md
    assert "### Tukey HSD, harmed near entrance (occupants)" in md
    assert "harmed near entrance (occupants): " in res.out  # the terminal's ANOVA line


def test_a_strangers_metric_is_described_by_plugins_show(stranger_site, on_path, run_cli):
    on_path(stranger_site, "asi_entrance_kit", "asi_kit_copy")
    res = run_cli("plugins", "show", "harmed_near_entrance")
    assert res.code == 0
    assert "[metric, from entrance_kit (asi-design-entrance-kit 0.1.0)]" in res.out
    assert "column: harmed_near_entrance   unit: occupants   compared in compare/batch: yes" in res.out
