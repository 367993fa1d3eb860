"""The hand-drawn plans in tests/data (the benchmark's family the generator does not make) pass validate.

``benchmarks/bench_policy.py`` judges the shooters on them; a plan that stopped validating (or
grew a warning) would quietly change what the benchmark measures.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from asi_design.io.registry import load_plan
from asi_design.world.check import design_check

DATA = Path(__file__).resolve().parents[1] / "data"
PLANS = sorted(DATA.glob("*.yaml"))


def test_the_family_is_there():
    assert {p.stem for p in PLANS} >= {"school_courtyard", "clinic_l", "library_open"}


@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.stem)
def test_hand_drawn_plan_validates_cleanly(run_cli, path):
    res = run_cli("validate", path)
    assert res.code == 0, res.err
    assert res.out.rstrip().endswith("OK")
    check = design_check(load_plan(path))
    assert check.ok and not check.warnings, [i.message for i in check.issues]
    plan = check.plan
    assert len(plan.exits) >= 4 and plan.hiding_places and plan.occupant_count >= 90
