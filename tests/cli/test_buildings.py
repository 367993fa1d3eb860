"""A building of several storeys through the command line: validate, simulate, evaluate, convert."""

from __future__ import annotations

import json
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "three_storey_office.yaml"


def test_simulate_without_a_shooter_evacuates_all_three_storeys(run_cli):
    res = run_cli("simulate", EXAMPLE, "--shooter", "none", "--runs", "3", "--json")
    assert res.code == 0, res.err
    doc = json.loads(res.out)
    assert [r["evacuated"] for r in doc["per_run"]] == [300, 300, 300]
    for r in doc["per_run"]:
        assert sorted(r["storey_outcomes"]) == ["0", "1", "2"]
        assert all(v["evacuated"] == 100 for v in r["storey_outcomes"].values())


def test_evaluate_reports_outcomes_by_storey_and_writes_the_usd_layer(run_cli, tmp_path):
    out = tmp_path / "report"
    res = run_cli("evaluate", EXAMPLE, "--shooter", "oracle", "--runs", "6", "--out", out, "--quiet")
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    storeys = data["variants"][0]["by_storey"]
    assert list(storeys) == ["0", "1", "2"]
    assert all(v["occupants"] == 100 for v in storeys.values())
    for v in storeys.values():
        assert abs(v["evacuated"] + v["harmed"] + v["sheltered"] + v["in_building"] - 100) < 1e-6
    assert storeys["1"]["harmed"] > 0  # the oracle climbs
    assert data["variants"][0]["layer"] == "results.usda" and (out / "results.usda").exists()  # tests/io
    md = (out / "report.md").read_text()
    assert "## Outcomes by storey" in md and "| Second floor | 100 |" in md


def test_a_building_converts_to_yaml_and_usd_and_back_unchanged(run_cli, tmp_path):
    again, usd = tmp_path / "again.yaml", tmp_path / "b.usda"
    assert run_cli("convert", EXAMPLE, again).code == 0
    assert run_cli("convert", EXAMPLE, usd).code == 0
    a = json.loads(run_cli("validate", EXAMPLE, "--json").out)["summary"]
    for other in (again, usd):
        b = json.loads(run_cli("validate", other, "--json").out)["summary"]
        assert a["fingerprint"] == b["fingerprint"]
        assert a["storeys"] == b["storeys"] and a["stairs"] == b["stairs"]
