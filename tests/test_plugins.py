"""Plugin discovery: built-ins and third parties through entry points, broken plugins contained.

The example distribution ``examples/plugin_bollards`` is really built and installed, with pip,
offline, into a temporary target directory that is put on ``sys.path`` (or ``PYTHONPATH``), so
the shared environment is never changed. Broken plugins are tiny real distributions (a
``.dist-info`` with ``entry_points.txt`` and a module) written to a temporary directory.
"""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from asi_design import io
from asi_design import plugins as pl
from asi_design.elements import apply_elements
from asi_design.errors import PlanError, UnknownNameError
from asi_design.floorplan import ElementSpec
from asi_design.testing import reference_plan

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "plugin_bollards"
BUILTIN_KINDS = {"wing_wall", "lockable_room", "glazed_partition", "corridor_bend"}


# ---------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def bollard_site(tmp_path_factory) -> Path:
    """The bollard example pip-installed (no network, no build isolation) into a fresh target."""
    src = tmp_path_factory.mktemp("src") / "plugin_bollards"
    shutil.copytree(EXAMPLE, src, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    site = tmp_path_factory.mktemp("site")
    env = {**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INPUT": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation", "--no-index",
         "--target", str(site), str(src)],
        capture_output=True, text=True, env=env, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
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
        pl.reset_plugins()

    yield add
    for path, prefixes in added:
        sys.path.remove(path)
        _forget_modules(prefixes)
    importlib.invalidate_caches()
    pl.reset_plugins()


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


BROKEN_MODULES = {
    "asi_broken_import": "raise RuntimeError('boom at import')\n",
    "asi_broken_hook": """
        from asi_design.hookspecs import hookimpl

        @hookimpl
        def asi_design_element_types():
            raise ValueError('boom in hook')
    """,
    "asi_broken_return": """
        from asi_design.hookspecs import hookimpl

        @hookimpl
        def asi_design_element_types():
            return ['not an element type']
    """,
    "asi_broken_dupe": """
        from asi_design.hookspecs import hookimpl
        from asi_design_plugins.wing_wall import WING_WALL

        @hookimpl
        def asi_design_element_types():
            return [WING_WALL]
    """,
    "asi_broken_spec": """
        from asi_design.hookspecs import hookimpl

        @hookimpl
        def asi_design_elements():  # a hook that does not exist
            return []
    """,
}
BROKEN_EPS = {"explodes": "asi_broken_import", "hookfail": "asi_broken_hook", "badreturn": "asi_broken_return",
              "dupe": "asi_broken_dupe", "typo": "asi_broken_spec"}


@pytest.fixture
def broken_site(tmp_path: Path) -> Path:
    return _fake_dist(tmp_path / "broken", "broken-plugins", BROKEN_EPS, BROKEN_MODULES)


# ---------------------------------------------------------------------- built-ins
def test_builtins_come_through_their_entry_point():
    infos = {i.name: i for i in pl.plugin_infos()}
    builtin = infos[pl.BUILTIN_ENTRY_POINT]
    assert builtin.status == "ok" and builtin.dist == "asi-design"
    assert {n for t, n in builtin.provides if t == "element"} == BUILTIN_KINDS
    assert set(pl.element_types()) >= BUILTIN_KINDS
    assert pl.provider_of("element", "wing_wall") is builtin


def test_builtins_load_directly_when_distribution_metadata_is_missing(monkeypatch):
    monkeypatch.setattr(pl, "_entry_points", lambda: [])
    pl.reset_plugins()
    try:
        (info,) = pl.plugin_infos()
        assert (info.name, info.status, info.dist) == (pl.BUILTIN_ENTRY_POINT, "ok", "asi-design")
        assert set(pl.element_types()) == BUILTIN_KINDS
    finally:
        monkeypatch.undo()
        pl.reset_plugins()


def test_unknown_kind_suggests_the_close_one():
    with pytest.raises(UnknownNameError, match=r"unknown design element kind 'wingwall' \(did you mean 'wing_wall'\?\)"):
        pl.get_element_type("wingwall")


# ---------------------------------------------------------------------- the example plugin
def test_example_plugin_is_found_through_its_entry_point(bollard_site, on_path):
    on_path(bollard_site, "asi_design_bollards")
    info = pl.provider_of("element", "bollard_row")
    assert info is not None
    assert (info.name, info.value, info.dist, info.version, info.status) == (
        "bollards", "asi_design_bollards", "asi-design-bollards", "0.1.0", "ok")
    assert str(bollard_site) in pl.get_element_type("bollard_row").build.__code__.co_filename
    assert set(pl.element_types()) == BUILTIN_KINDS | {"bollard_row"}


def test_example_element_resolves_from_a_spec_and_changes_the_grid_as_declared(bollard_site, on_path):
    from asi_design.raster import GridFrame, cells_touched, rasterize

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
    changed = (g1.blocks_occupants != g0.blocks_occupants)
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
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests")],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "4 passed" in proc.stdout


# ---------------------------------------------------------------------- broken plugins
def test_broken_plugins_are_recorded_not_fatal(broken_site, on_path, capsys):
    on_path(broken_site, "asi_broken_")
    infos = {i.name: i for i in pl.plugin_infos()}
    err = capsys.readouterr().err
    expected = {
        "explodes": "RuntimeError: boom at import",
        "hookfail": "ValueError: boom in hook",
        "badreturn": "not asi_design.elements.ElementType",
        "dupe": "element 'wing_wall' is already provided by builtin_elements (asi-design)",
        "typo": "unknown hook 'asi_design_elements'",
    }
    for name, text in expected.items():
        assert infos[name].status == "broken", name
        assert infos[name].dist == "broken-plugins" and infos[name].version == "0.1"
        assert text in infos[name].error, (name, infos[name].error)
        assert "\n" not in infos[name].error
        assert err.count(f"plugin {name!r} (broken-plugins) is broken") == 1
    assert infos[pl.BUILTIN_ENTRY_POINT].status == "ok"
    assert set(pl.element_types()) == BUILTIN_KINDS
    assert pl.provider_of("element", "wing_wall").name == pl.BUILTIN_ENTRY_POINT
    pl.plugin_infos()
    assert capsys.readouterr().err == ""  # warned once, not on every use


def test_broken_plugin_shows_in_list_and_leaves_other_commands_working(broken_site, on_path, run_cli, small_yaml):
    on_path(broken_site, "asi_broken_")
    res = run_cli("plugins", "list")
    assert res.code == 0
    explodes = next(ln for ln in res.out.splitlines() if ln.startswith("explodes"))
    assert explodes.split()[:5] == ["explodes", "-", "broken-plugins", "0.1", "broken:"]
    assert "RuntimeError: boom at import" in explodes
    assert "5 plugins failed to load and were skipped." in res.out
    assert run_cli("validate", str(small_yaml)).code == 0
    spec = ElementSpec(kind="wing_wall", params={"at": [6, 9], "length": 2.0, "angle": 0})
    plan = apply_elements(reference_plan().replace(elements=(spec,)))
    assert np.isclose(plan.obstacles[-1].area.area, 2.0 * 0.15)
    unknown = run_cli("validate", str(small_yaml.with_suffix(".dxf")))
    assert unknown.code == 2 and "unknown plan format '.dxf'" in unknown.err


def test_broken_plugin_in_a_real_process_warns_once_and_exits_zero(broken_site, tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(broken_site), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "asi_design", "plugins", "list", "--json"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0, proc.stderr
    import json

    rows = {r["name"]: r for r in json.loads(proc.stdout)}
    assert rows["explodes"]["status"] == "broken" and rows["wing_wall"]["status"] == "ok"
    warnings = [ln for ln in proc.stderr.splitlines() if "warning: plugin" in ln]
    assert len(warnings) == 5 and "Traceback" not in proc.stderr


# ---------------------------------------------------------------------- other hooks
LOADER_PLUGIN = {
    "asi_points_plugin": """
        import json
        import shapely
        from asi_design.floorplan import FloorPlan, Exit
        from asi_design.hookspecs import hookimpl
        from asi_design.io import Loader
        from asi_design.plugins import Metric

        def _read(path):
            d = json.loads(path.read_text())
            return FloorPlan(name=d["name"], outline=shapely.box(0, 0, d["w"], d["h"]),
                             exits=(Exit(id="entrance", role="main_entrance", at=(0, d["h"] / 2), width=2.0),))

        def harmed_share(record):
            return record["harmed"] / record["occupants"]

        def still(**options):
            "a shooter that never moves"
            return ("still", options)

        @hookimpl
        def asi_design_layout_loaders():
            return [Loader(name="boxjson", suffixes=(".boxjson",), read=_read, description="a box from JSON")]

        @hookimpl
        def asi_design_metrics():
            return [Metric(name="harmed_share", function=harmed_share, description="harmed / occupants", unit="1"),
                    ("evacuated_count", lambda r: float(r["evacuated"]))]

        @hookimpl
        def asi_design_shooter_policies():
            return [("still", still)]
    """,
}


def test_loader_metric_and_shooter_hooks_fill_their_registries(tmp_path, on_path, run_cli):
    on_path(_fake_dist(tmp_path / "site", "points-plugin", {"points": "asi_points_plugin"}, LOADER_PLUGIN),
            "asi_points_plugin")
    f = tmp_path / "hall.boxjson"
    f.write_text('{"name": "Hall", "w": 12, "h": 8}', encoding="utf-8")
    plan = io.load_plan(f)  # the suffix is unknown to the built-ins: plugins load lazily here
    assert plan.name == "Hall" and plan.area == 96.0
    assert "boxjson" in io.LOADERS
    m = pl.metrics().get("harmed_share")
    assert m.function({"harmed": 30, "occupants": 120}) == 0.25 and m.unit == "1"
    assert pl.metrics().get("evacuated_count").function({"evacuated": 7}) == 7.0
    assert pl.shooter_policies().get("still")(speed=0) == ("still", {"speed": 0})
    from asi_design.shooters import SHOOTERS, get_shooter

    assert get_shooter("still", speed=1) == ("still", {"speed": 1})  # the simulator's registry has it too
    res = run_cli("plugins", "list")
    kinds = {ln.split()[0]: ln.split()[1] for ln in res.out.splitlines()[1:] if ln.strip()}
    assert kinds["boxjson"] == "loader" and kinds["harmed_share"] == "metric" and kinds["still"] == "shooter"
    res = run_cli("plugins", "show", "boxjson")
    assert "suffixes: .boxjson   writes: no" in res.out
    pl.reset_plugins()
    assert "boxjson" not in io.LOADERS and "still" not in SHOOTERS  # reset takes them out again
    assert "greedy" in SHOOTERS


def test_a_plugin_cannot_replace_a_builtin_shooter(tmp_path, on_path):
    code = {"asi_greedy_thief": """
        from asi_design.hookspecs import hookimpl

        @hookimpl
        def asi_design_shooter_policies():
            return [("greedy", lambda **kw: None)]
    """}
    on_path(_fake_dist(tmp_path / "site", "greedy-thief", {"greedy_thief": "asi_greedy_thief"}, code), "asi_greedy_thief")
    info = next(i for i in pl.plugin_infos() if i.name == "greedy_thief")
    assert info.broken and "shooter 'greedy' is already provided by asi-design itself" in info.error
    from asi_design.shooters import SHOOTERS

    assert SHOOTERS.get("greedy").__name__ == "GreedyShooter"


def test_a_plugin_cannot_take_a_builtin_suffix(tmp_path, on_path):
    code = {"asi_yaml_thief": """
        from asi_design.hookspecs import hookimpl
        from asi_design.io import Loader

        @hookimpl
        def asi_design_layout_loaders():
            return [Loader(name="myyaml", suffixes=(".yaml",), read=lambda p: None)]
    """}
    on_path(_fake_dist(tmp_path / "site", "yaml-thief", {"thief": "asi_yaml_thief"}, code), "asi_yaml_thief")
    info = next(i for i in pl.plugin_infos() if i.name == "thief")
    assert info.broken and "claims built-in suffix '.yaml'" in info.error
    assert "myyaml" not in io.LOADERS


def test_show_unknown_name_suggests(run_cli):
    res = run_cli("plugins", "show", "glazed_partiton")
    assert res.code == 2
    assert res.err_lines == ["asi-design: error: no plugin provides anything named 'glazed_partiton' "
                             "(did you mean 'glazed_partition'?)"]
