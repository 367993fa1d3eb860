"""Shared fixtures: a small hand-built plan and a way to run the CLI in-process.

The small plan is a 20 x 10 m box split by one interior wall at x = 10 with a door, a main
entrance on the west wall, one exit on the south wall, one hiding place in the east room and a
shooter spawn by the entrance. Engineers may add fixtures here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest
from shapely.geometry import Polygon

from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Spawn, Wall

SMALL_PLAN_YAML = """\
asi_layout: 1
name: Small box
units: m
footprint:
  outline: [[0, 0], [20, 0], [20, 10], [0, 10]]
wall_thickness: {exterior: 0.3, interior: 0.15}
walls:
  - [[10, 0], [10, 10]]
doors:
  - {at: [10, 5], width: 1.0}
exits:
  - {id: entrance, role: main_entrance, at: [0, 5], width: 2.0}
  - {id: exit-1, at: [15, 0], width: 1.0}
hiding_places:
  - {id: hide-1, area: [[12, 6], [16, 6], [16, 9], [12, 9]], capacity: 5}
shooter_spawn: {center: [3, 5], size: [4, 4]}
occupants: {count: 10}
"""


def build_small_plan() -> FloorPlan:
    """The plan :data:`SMALL_PLAN_YAML` describes, built by hand (no reader involved)."""
    return FloorPlan(
        name="Small box",
        outline=Polygon([(0, 0), (20, 0), (20, 10), (0, 10)]),
        exterior_thickness=0.3,
        interior_thickness=0.15,
        walls=(Wall(path=((10, 0), (10, 10))),),
        doors=(Door(at=(10, 5), width=1.0),),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 5), width=2.0),
            Exit(id="exit-1", at=(15, 0), width=1.0),
        ),
        hiding_places=(HidingPlace(id="hide-1", area=Polygon([(12, 6), (16, 6), (16, 9), (12, 9)]), capacity=5),),
        shooter_spawn=Spawn(center=(3, 5), size=(4, 4)),
        occupant_count=10,
    )


def pytest_sessionstart(session) -> None:
    """With xdist workers, fill numba's cache first, one build per process (tests/_warm_kernels.py).

    Only the controller does it, and only when workers will run; a warm cache makes it a few
    seconds of loading. A failure here is left to the tests themselves to report.
    """
    config = session.config
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "tests._warm_kernels", which],
            cwd=root,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for which in ("serial", "parallel")
    ]
    for p in procs:
        try:
            p.wait(timeout=600)
        except subprocess.TimeoutExpired:
            p.kill()


def pytest_configure(config) -> None:
    """pytest-xdist hands out test files in collection order, not by how many tests each has.

    Its default (``--loadscope-reorder``) sends the files with the most tests first, which are
    the quick parametrized ones, and leaves the few long tests (the documents, the fuzzers, the
    killed search) to the end, where one worker runs them while the other waits. In path order
    the long files come in the middle and the run ends on the small ones of ``tests/world``.
    """
    if getattr(config.option, "loadscopereorder", False):
        config.option.loadscopereorder = False


def pytest_report_header(config) -> str:
    """Say whether the optional IFC sample layer (tests/io/test_ifc_samples.py) is collected, and from where."""
    from tests.io.ifc_data import sample_layer_line

    return sample_layer_line()


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    """``-q`` (as in ``make test``) hides the header, so the sample-layer line comes at the end instead."""
    if config.get_verbosity() < 0:
        from tests.io.ifc_data import sample_layer_line

        terminalreporter.write_line(sample_layer_line())


@pytest.fixture
def small_plan() -> FloorPlan:
    """A 20 x 10 m box: one interior wall with a door, entrance + one exit, one hiding place, spawn."""
    return build_small_plan()


@pytest.fixture
def small_yaml(tmp_path: Path) -> Path:
    """:data:`SMALL_PLAN_YAML` written to ``tmp_path/small.yaml``."""
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_PLAN_YAML, encoding="utf-8")
    return path


@dataclass(frozen=True)
class CliResult:
    """What one ``asi-design`` invocation did."""

    code: int
    out: str
    err: str

    @property
    def err_lines(self) -> list[str]:
        return [ln for ln in self.err.splitlines() if ln.strip()]


@pytest.fixture
def run_cli(capsys):
    """``run_cli(*args) -> CliResult``: calls :func:`asi_design.cli.main` in-process, capturing output."""
    from asi_design.cli import main

    def run(*args) -> CliResult:
        capsys.readouterr()
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return CliResult(code=code, out=out, err=err)

    return run


def cli_imports(*args) -> tuple[int, bool, bool]:
    """``asi-design ARGS`` in a fresh interpreter: ``(exit code, torch imported, stable_baselines3 imported)``.

    In-process runs cannot tell: another test may have imported torch already.
    """
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from asi_design.cli import main\n"
        f"rc = main({[str(a) for a in args]!r})\n"
        "print('rc', rc, 'torch' in sys.modules, 'stable_baselines3' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    _, rc, torch, sb3 = done.stdout.strip().splitlines()[-1].split()
    return int(rc), torch == "True", sb3 == "True"
