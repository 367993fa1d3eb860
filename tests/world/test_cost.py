"""The memory estimate against measured peak memory, and the refusal it drives (issue 32).

Each measurement runs in a fresh process that first builds a small world (so numba's compiler,
on a fresh clone, or its cache loading is done), then resets the kernel's high-water mark
(``/proc/self/clear_refs``) and reads ``VmHWM`` less the resident size once the plan is read; so
neither this test process, another measurement nor the compiler pollutes it. Plans: the synthetic
offices of ``benchmarks/bench_raster.py`` (goals grow with the floor) and an empty square (one
goal, all floor).
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import shapely

from asi_design.core.errors import ConfigError, PlanError, PlanTooLargeError
from asi_design.plan.floorplan import MAIN_ENTRANCE, Exit, FloorPlan, Spawn
from asi_design.world.cost import check_cost, estimate, format_bytes, parse_memory

ROOT = Path(__file__).resolve().parents[2]

_MEASURE = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("bench_raster", sys.argv[1])
bench = importlib.util.module_from_spec(spec); spec.loader.exec_module(bench)
import shapely
from asi_design.plan.floorplan import MAIN_ENTRANCE, Exit, FloorPlan, Spawn
from asi_design.world.build import build_world
from asi_design.world.check import design_check
from asi_design.world.cost import estimate
kind, w, d, stage = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
if kind == "office":
    plan = bench.synthetic_office(w, d)
else:
    plan = FloorPlan(name="square", outline=shapely.box(0, 0, w, d),
                     exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, d / 2), width=2.0),),
                     shooter_spawn=Spawn(center=(w / 2, d / 2)))
_ = plan.inner_floor
def status(key):
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) * 1024 for l in f if l.startswith(key))
small = FloorPlan(name="warm", outline=shapely.box(0, 0, 12, 8),
                  exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 4), width=2.0),),
                  shooter_spawn=Spawn(center=(6, 4)))
build_world(small, cell=0.25) if stage == "world" else design_check(small, cell=0.25)  # compiled or loaded: warm
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # the high-water mark back to what is resident now: the warm-up's peak is not the plan's
base = status("VmRSS")
if stage == "world":
    build_world(plan)
else:
    design_check(plan, cell=0.25)
peak = status("VmHWM") - base
est = estimate(plan, cell=0.25, fields=stage == "world").total
print(json.dumps({"measured": peak, "estimated": est}))
"""

CASES = [
    ("office", 60, 40, "world"),  # 2,400 m2, 11 goals
    ("office", 125, 80, "world"),  # 10,000 m2, 26 goals
    ("square", 100, 100, "world"),  # 10,000 m2 of open floor, 1 goal
    ("office", 60, 40, "check"),  # what validate does
    ("office", 125, 80, "check"),
    ("square", 200, 200, "check"),  # 40,000 m2
]


def _measure(case) -> dict:
    kind, w, d, stage = case
    out = subprocess.run(
        [sys.executable, "-c", _MEASURE, str(ROOT / "benchmarks" / "bench_raster.py"), kind, str(w), str(d), stage],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        timeout=120,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads VmRSS from /proc")
def test_estimate_within_30_percent_of_measured_peak():
    with ThreadPoolExecutor(2) as pool:
        results = list(pool.map(_measure, CASES))
    for case, r in zip(CASES, results):
        ratio = r["estimated"] / r["measured"]
        assert 0.7 <= ratio <= 1.3, (case, format_bytes(r["measured"]), format_bytes(r["estimated"]), ratio)


def _square(side: float) -> FloorPlan:
    return FloorPlan(
        name="square",
        outline=shapely.box(0, 0, side, side),
        exits=(Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, side / 2), width=2.0),),
        shooter_spawn=Spawn(center=(side / 2, side / 2)),
    )


def test_estimate_grows_with_cells_goals_and_processes():
    plan = _square(100)
    one = estimate(plan, cell=0.25)
    assert one.shape == (402, 402) and one.goals == 1 and one.phases == 1
    assert estimate(plan, cell=0.5).total < one.total / 3.5  # a quarter of the cells
    assert estimate(plan, cell=0.25, jobs=2).total == 2 * one.total
    assert estimate(plan, cell=0.25, fields=False).total < one.total
    assert estimate(plan, cell=0.25, envs=64).envs > 0


def test_refusal_is_one_line_with_the_estimate_budget_and_way_out():
    plan = _square(1500)
    with pytest.raises(PlanTooLargeError) as err:
        check_cost(plan, cell=0.25, fields=False, limit=parse_memory("200MB"))
    text = str(err.value)
    assert isinstance(err.value, PlanError) and err.value.exit_code == 2
    assert "\n" not in text and "estimated peak memory" in text and "200 MB" in text and "--cell" in text
    assert check_cost(_square(60), cell=0.25, limit=parse_memory("2GB")).total < 2**30


@pytest.mark.parametrize(
    ("text", "size"), [("2GB", 2 * 2**30), ("500MB", 500 * 2**20), ("300", 300 * 2**20), ("1.5g", 3 * 2**29)]
)
def test_parse_memory(text, size):
    assert parse_memory(text) == size


@pytest.mark.parametrize("text", ["", "0", "-1GB", "2x", "GB"])
def test_parse_memory_refuses(text):
    with pytest.raises(ConfigError):
        parse_memory(text)


def test_validate_refuses_a_1500_m_plan_before_rasterising(tmp_path):
    plan = tmp_path / "big.yaml"
    plan.write_text(
        "asi_layout: 1\nname: Big square\nunits: m\n"
        "footprint:\n  outline: [[0, 0], [1500, 0], [1500, 1500], [0, 1500]]\n  holes: []\n"
        "exits:\n  - {id: entrance, role: main_entrance, at: [750, 0], width: 2.0}\n"
        "shooter_spawn: {center: [750, 750], size: [4, 4]}\noccupants: {count: 100}\n"
    )
    out = subprocess.run(
        [sys.executable, "-m", "asi_design", "validate", str(plan), "--memory-limit", "200MB"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert "estimated peak memory" in lines[0] and "budget of 200 MB" in lines[0] and "--cell" in lines[0]
    assert out.stdout == ""


def test_a_batch_file_whose_plan_is_too_large_is_refused_before_any_work(tmp_path, run_cli):
    plan = tmp_path / "big.yaml"
    plan.write_text(
        "asi_layout: 1\nname: Big square\nunits: m\n"
        "footprint:\n  outline: [[0, 0], [600, 0], [600, 600], [0, 600]]\n  holes: []\n"
        "exits:\n  - {id: entrance, role: main_entrance, at: [300, 0], width: 2.0}\n"
        "shooter_spawn: {center: [300, 300], size: [4, 4]}\noccupants: {count: 100}\n"
    )
    batch = tmp_path / "batch.yaml"
    batch.write_text("asi_batch: 1\nname: too big\nbase: big.yaml\nruns: 4\nvariants:\n  - name: as designed\n")
    out = tmp_path / "out"
    r = run_cli("batch", batch, "--memory-limit", "100MB", "--shooter", "greedy", "--out", out)
    assert r.code == 2 and len(r.err_lines) == 1, r.err
    assert "estimated peak memory" in r.err_lines[0] and "budget of 100 MB" in r.err_lines[0], r.err_lines
    assert str(plan) in r.err_lines[0] and not out.exists()  # the plan named, nothing written


def test_pool_estimate_within_30_percent_of_its_traced_peak():
    """The layout pool derives its fields goal by goal: its peak is what it keeps plus one goal's temporaries.

    Building it goal by goal is what keeps :data:`~asi_design.world.cost.POOL_GOAL_BYTES` at 5
    bytes; all goals at once in int64 held about eight times the pool at its peak.
    """
    import tracemalloc

    from asi_design.sim.pool import LayoutPool
    from asi_design.world.build import build_world

    spec = importlib.util.spec_from_file_location("bench_raster", ROOT / "benchmarks" / "bench_raster.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    plan = bench.synthetic_office(60, 40)
    world = build_world(plan, cell=0.25)
    tracemalloc.start()
    try:
        pool = LayoutPool.build([world])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    est = estimate(plan, cell=0.25, envs=1)
    assert est.goals * est.phases >= 5  # enough goals that a per-goal temporary would show
    assert 0.7 <= est.pool / peak <= 1.3, (format_bytes(est.pool), format_bytes(peak))
    assert pool.field_dir.nbytes == est.goals * est.phases * world[0].shape[0] * world[0].shape[1]


def test_the_batch_size_counts_in_every_process():
    plan = _square(60)
    one = estimate(plan, cell=0.25, envs=64)
    two = estimate(plan, cell=0.25, envs=64, jobs=2)
    assert one.envs > 64 * 256 * 1024 and two.total == 2 * one.total  # each process simulates its own envs
    assert estimate(plan, cell=0.25, envs=128).total - one.total == one.envs  # linear in the batch size


def test_a_batch_too_wide_for_the_budget_is_refused_naming_it(tmp_path, run_cli):
    plan = tmp_path / "box.yaml"
    plan.write_text(
        "asi_layout: 1\nname: Box\nunits: m\n"
        "footprint:\n  outline: [[0, 0], [30, 0], [30, 20], [0, 20]]\n  holes: []\n"
        "exits:\n  - {id: entrance, role: main_entrance, at: [15, 0], width: 2.0}\n"
        "shooter_spawn: {center: [15, 10], size: [4, 4]}\noccupants: {count: 100}\n"
    )
    wide = run_cli("simulate", plan, "--shooter", "greedy", "--runs", "4", "--envs", "4000", "--memory-limit", "500MB")
    assert wide.code == 2 and len(wide.err_lines) == 1, wide.err
    assert "4000 environments" in wide.err_lines[0] and "budget of 500 MB" in wide.err_lines[0]
    narrow = run_cli("simulate", plan, "--shooter", "greedy", "--runs", "4", "--memory-limit", "500MB", "--json")
    assert narrow.code == 0, narrow.err
