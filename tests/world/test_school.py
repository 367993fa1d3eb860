"""The reference school (layouts/school.yaml and .usda) is one building in both files.

school.usda is generated from school.yaml (layouts/README.md); this is the check that the two
still agree, as test_office.py is for the office: the same storeys at the same elevations, the
same stairs, and storey for storey the same plan, so a study of either file is a study of the
same building (their fingerprints are equal).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from asi_design.io.registry import load_plan
from asi_design.plan.diff import plan_differences

LAYOUTS = Path(__file__).resolve().parents[2] / "layouts"
SCHOOL_YAML = LAYOUTS / "school.yaml"
SCHOOL_USDA = LAYOUTS / "school.usda"


@pytest.fixture(scope="module")
def school():
    return load_plan(SCHOOL_YAML)


@pytest.fixture(scope="module")
def school_usd():
    return load_plan(SCHOOL_USDA)


def test_yaml_and_usda_load_to_the_same_building(school, school_usd):
    assert school_usd.fingerprint() == school.fingerprint()
    assert school_usd.levels == school.levels and school_usd.flights == school.flights
    a, b = school.building, school_usd.building
    assert b.name == a.name
    assert [(s.id, s.name, s.elevation) for s in b.storeys] == [(s.id, s.name, s.elevation) for s in a.storeys]
    assert b.stairs == a.stairs
    for sa, sb in zip(a.storeys, b.storeys):
        assert plan_differences(sa.plan, sb.plan) == [], sa.id


def test_the_school_in_numbers(school_usd):
    b = school_usd.building
    assert [(s.id, s.elevation) for s in b.storeys] == [("0", 0.0), ("1", 4.0), ("2", 8.0)]
    assert [(st.id, st.width, st.storeys) for st in b.stairs] == [
        ("west", 1.5, ("0", "1", "2")),
        ("east", 1.5, ("0", "1", "2")),
    ]
    assert school_usd.area == pytest.approx(6000.0)
    assert school_usd.occupant_count == 300
    assert [len(s.plan.exits) for s in b.storeys] == [4, 0, 0]  # upper storeys are left by the stairs
    assert school_usd.entrance is not None and school_usd.entrance.id == "main"
    assert len(school_usd.hiding_places) == 12 and all(h.protected for h in school_usd.hiding_places)
