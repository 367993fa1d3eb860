"""The house stays one-way: every import of every module runs down the pipeline, none in a circle.

``docs/architecture.md`` draws the stages; this reads the code's own imports (those inside
functions and under ``TYPE_CHECKING`` included, since they are edges all the same) and checks
them against the allowed dependencies written out below, so an upward import fails here the
day it is written instead of turning up in a review.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "asi_design"

#: What each stage may import (besides itself). ``cli`` and ``__main__`` may import everything.
ALLOWED = {
    "core": set(),
    "plugins": {"core"},
    "plan": {"core"},
    "io": {"core", "plugins", "plan"},
    "elements": {"core", "plugins", "plan"},
    "world": {"core", "plan", "elements"},
    "sim": {"core", "world"},
    "policy": {"core", "plan", "io", "world", "sim"},
    "shooters": {"core", "plugins", "sim", "policy"},
    "runs": {"core", "plugins", "plan", "io", "elements", "world", "sim", "shooters"},
    "drawing": {"core", "plan", "elements", "world", "sim"},
    "analysis": {"core", "plan", "runs", "drawing", "sim"},
    "search": {"core", "plan", "io", "elements", "world", "shooters", "runs", "drawing", "analysis"},
    "testing": {"core", "plan", "io", "elements", "world", "sim", "shooters", "runs"},
}
#: ``sim`` reads only the grid's types from ``world``.
NARROW = {("sim", "world"): {"asi_design.world.grid"}}
TOP = {"cli", "__main__"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every ``asi_design`` module ``path`` imports, resolved to module names."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("asi_design")}
        elif (
            isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("asi_design") and not node.level
        ):
            for a in node.names:  # "from asi_design.io import _ifc_model" names a module
                sub = f"{node.module}.{a.name}"
                out.add(sub if _exists(sub) else node.module)
    return {m for m in out if m.split(".")[0] == "asi_design"}


def _exists(module: str) -> bool:
    p = ROOT.joinpath(*module.split("."))
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
EDGES = {m: _imports(p) for m, p in MODULES.items()}


def test_every_stage_is_listed():
    stages = {_stage(m) for m in MODULES} - {""}
    assert stages == set(ALLOWED) | TOP


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_run_down_the_pipeline(module):
    stage = _stage(module)
    if stage in TOP or not stage:
        return
    wrong = []
    for target in sorted(EDGES[module]):
        other = _stage(target)
        if other in ("", stage):
            if not other and module != "asi_design":
                wrong.append(f"{target} (the package face: import the module that defines the name)")
            continue
        if other not in ALLOWED[stage]:
            wrong.append(f"{target} ({stage} may import only {sorted(ALLOWED[stage]) or 'nothing of asi_design'})")
        elif (stage, other) in NARROW and target not in NARROW[(stage, other)]:
            wrong.append(f"{target} ({stage} may import only {sorted(NARROW[(stage, other)])} of {other})")
    assert not wrong, f"{module} imports " + "; ".join(wrong)


def test_no_module_imports_itself_in_a_circle():
    g = nx.DiGraph((m, t) for m, ts in EDGES.items() for t in ts if t in MODULES and t != m)
    cycles = list(nx.simple_cycles(g))
    assert cycles == [], f"import cycles: {cycles[:3]}"


def test_first_party_plugins_use_the_public_stages_only():
    """``plugins/`` is built like a third party's: it never reaches into the command line."""
    for path in sorted((ROOT / "plugins").glob("*.py")):
        stages = {_stage(t) for t in _imports(path)}
        assert not stages & TOP, (path.name, stages)


def test_the_allowed_graph_itself_has_no_circle():
    g = nx.DiGraph((a, b) for a, bs in ALLOWED.items() for b in bs)
    assert nx.is_directed_acyclic_graph(g)
