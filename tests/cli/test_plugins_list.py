"""``asi-design plugins list``: the built-ins are listed too; a plugin that provides nothing is a warning."""

from __future__ import annotations

import importlib
import json
import sys
import textwrap
from pathlib import Path

import pytest

from asi_design.plugins.manager import reset_plugins


def _fake_dist(site: Path, dist: str, entry_points: dict[str, str], modules: dict[str, str]) -> None:
    """A minimal installed distribution on ``site``: METADATA, entry_points.txt and top-level modules."""
    info = site / f"{dist.replace('-', '_')}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n", encoding="utf-8")
    eps = "\n".join(f"{k} = {v}" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[asi_design]\n{eps}\n", encoding="utf-8")
    for name, code in modules.items():
        (site / f"{name}.py").write_text(textwrap.dedent(code), encoding="utf-8")


@pytest.fixture
def empty_plugins(tmp_path: Path):
    """Two installed plugins that load but provide nothing: no hook at all, and a hook returning []."""
    site = tmp_path / "site"
    _fake_dist(
        site,
        "asi-nothing",
        {"nothing": "asi_nothing_mod", "empty_hook": "asi_empty_hook_mod"},
        {
            "asi_nothing_mod": "VALUE = 1\n",
            "asi_empty_hook_mod": """
                from asi_design.plugins import hookimpl

                @hookimpl
                def asi_design_element_types():
                    return []
            """,
        },
    )
    sys.path.insert(0, str(site))
    importlib.invalidate_caches()
    reset_plugins()
    yield
    sys.path.remove(str(site))
    for name in ("asi_nothing_mod", "asi_empty_hook_mod"):
        sys.modules.pop(name, None)
    importlib.invalidate_caches()
    reset_plugins()


def test_list_names_the_builtin_shooters_and_loaders(run_cli):
    res = run_cli("plugins", "list", "--json")
    assert res.code == 0, res.err
    rows = {(r["type"], r["name"]): r for r in json.loads(res.out)}
    for kind, name in [("shooter", s) for s in ("ppo", "greedy", "random", "oracle", "none")] + [
        ("loader", f) for f in ("yaml", "usd", "ifc")
    ]:
        row = rows[(kind, name)]
        assert (row["dist"], row["status"], row["plugin"]) == ("asi-design", "ok", None), row
    assert rows[("element", "wing_wall")]["dist"] == "asi-design"  # the first-party plugin's, as before
    text = run_cli("plugins", "list", "--type", "shooter")
    assert text.code == 0 and "greedy" in text.out and "oracle" in text.out and "wing_wall" not in text.out


def test_a_plugin_that_provides_nothing_is_a_warning_row(run_cli, empty_plugins):
    res = run_cli("plugins", "list", "--json")
    assert res.code == 0, res.err
    rows = {r["name"]: r for r in json.loads(res.out) if r["type"] == "-"}
    nothing, empty = rows["nothing"], rows["empty_hook"]
    assert nothing["status"] == "warning" and empty["status"] == "warning"
    assert (
        nothing["error"]
        == "provides nothing: 'asi_nothing_mod' implements no asi-design hook (asi_design.plugins.hookimpl)"
    )
    assert empty["error"] == "provides nothing: its hooks (asi_design_element_types) return no item"
    text = run_cli("plugins", "list")
    line = next(ln for ln in text.out.splitlines() if ln.startswith("nothing "))
    assert "warning: provides nothing" in line and "ok (provides nothing)" not in text.out
