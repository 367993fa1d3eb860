"""Optional extras: the extras pyproject.toml declares match the code's map, and a missing one is one line.

The missing-extra runs start a fresh interpreter in which the extra's module cannot be imported
(``sys.modules[name] = None`` makes every import of it raise ``ModuleNotFoundError``, as an
uninstalled package does), so they exercise the real command line, not a patched function.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from asi_design.core.extras import EXTRAS, MissingExtraError, extra_for, import_extra

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _requirement_names(reqs: list[str]) -> set[str]:
    return {re.split(r"[\[<>=!~; ]", r, maxsplit=1)[0].lower() for r in reqs}


def test_every_extra_in_the_code_is_declared_with_its_modules_and_all_holds_them():
    declared = PYPROJECT["project"]["optional-dependencies"]
    dists = {"ifc": "ifcopenshell", "dxf": "ezdxf", "cluster": "dask", "search": "optuna", "jupedsim": "jupedsim"}
    assert set(EXTRAS) == set(dists)
    for extra, dist in dists.items():
        assert dist in _requirement_names(declared[extra]), extra
    (everything,) = declared["all"]
    assert set(everything[everything.index("[") + 1 : everything.index("]")].split(",")) == set(EXTRAS)


def test_extra_modules_are_not_base_dependencies_and_pillow_is():
    base = _requirement_names(PYPROJECT["project"]["dependencies"])
    assert not base & {"ifcopenshell", "dask", "distributed", "ezdxf", "optuna", "jupedsim"}
    assert {"pillow", "torch", "gymnasium", "stable-baselines3"} <= base


@pytest.mark.parametrize(
    "module, extra",
    [
        ("ifcopenshell", "ifc"),
        ("ifcopenshell.geom", "ifc"),
        ("distributed", "cluster"),
        ("dask.array", "cluster"),
        ("numpy", None),
        ("ifcopenshellx", None),
        (None, None),
    ],
)
def test_extra_for_maps_top_level_modules(module, extra):
    assert extra_for(module) == extra


def test_import_extra_names_the_extra_and_lets_other_failures_through(monkeypatch):
    monkeypatch.setitem(sys.modules, "ezdxf", None)
    with pytest.raises(
        MissingExtraError,
        match=r"reading DXF needs the optional extra \[dxf\]: "
        r"pip install 'asi-design\[dxf\]'",
    ) as info:
        import_extra("ezdxf", "reading DXF")
    assert info.value.exit_code == 2
    with pytest.raises(ModuleNotFoundError):  # not an extra's module: a real fault, not hidden
        import_extra("asi_design_no_such_module", "anything")


def _cli_without(module: str, *argv: str, cwd: Path) -> subprocess.CompletedProcess:
    code = (
        f"import sys; sys.modules[{module!r}] = None\n"
        "from asi_design.cli import main\n"
        f"raise SystemExit(main({list(argv)!r}))"
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=120)


def test_convert_ifc_without_the_ifc_extra_says_which_to_install(tmp_path):
    src = tmp_path / "x.ifc"
    src.write_text("ISO-10303-21;\nEND-ISO-10303-21;\n")
    out = tmp_path / "y.yaml"
    res = _cli_without("ifcopenshell", "convert", str(src), str(out), cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == (
        "asi-design: error: reading .ifc plans needs the optional extra [ifc]: pip install 'asi-design[ifc]'"
    )
    assert "Traceback" not in res.stderr and not out.exists()


def test_json_error_names_the_extra_too(tmp_path):
    src = tmp_path / "x.ifc"
    src.write_text("ISO-10303-21;\nEND-ISO-10303-21;\n")
    res = _cli_without("ifcopenshell", "validate", str(src), "--json", cwd=tmp_path)
    assert res.returncode == 2
    assert '"exit_code": 2' in res.stdout and "asi-design[ifc]" in res.stdout


def test_scheduler_without_the_cluster_extra_says_which_to_install(tmp_path):
    plan, other = ROOT / "layouts" / "office.yaml", tmp_path / "variant.yaml"
    other.write_text(plan.read_text())
    res = _cli_without(
        "distributed",
        "compare",
        str(plan),
        str(other),
        "--runs",
        "2",
        "--shooter",
        "greedy",
        "--scheduler",
        "tcp://127.0.0.1:1",
        "--out",
        str(tmp_path / "rep"),
        cwd=tmp_path,
    )
    assert res.returncode == 2, res.stderr
    assert "--scheduler (running on a Dask cluster) needs the optional extra [cluster]" in res.stderr
    assert "pip install 'asi-design[cluster]'" in res.stderr and "Traceback" not in res.stderr
