"""Egress times in a comparison: each variant's 50 % and 90 % out against the baseline, with CIs."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from asi_design.analysis._dist import t_ppf


def _walled(small_yaml, tmp_path):
    other = tmp_path / "walled.yaml"
    text = small_yaml.read_text().replace("name: Small box", "name: Small box walled")
    other.write_text(text + "elements:\n  - {kind: wing_wall, at: [10, 5.6], length: 1.5, angle: 0}\n")
    return other


@pytest.mark.parametrize("pairing", ["paired", "independent"])
def test_compare_gives_the_egress_times_with_cis_that_the_runs_recompute(run_cli, small_yaml, tmp_path, pairing):
    out = tmp_path / "cmp"
    extra = ["--independent"] if pairing == "independent" else []
    res = run_cli(
        "compare",
        small_yaml,
        _walled(small_yaml, tmp_path),
        "--shooter",
        "greedy",
        "--runs",
        12,
        "--out",
        out,
        "--json",
        *extra,
    )
    assert res.code == 0, res.err
    egress = json.loads(res.out)["comparison"]["egress"]
    assert [(r["variant"], r["time"]) for r in egress] == [("walled", "evacuated_50_s"), ("walled", "evacuated_90_s")]
    rows = list(csv.DictReader((out / "runs.csv").open()))
    for r in egress:

        def times(v, key=r["time"]):
            return {
                int(x["run_index"]): float(x[key]) if x[key] not in ("", "None") else np.nan
                for x in rows
                if x["variant"] == v
            }

        a, b = times("small"), times("walled")
        if pairing == "paired":
            d = np.array([b[i] - a[i] for i in sorted(a) if np.isfinite(a[i]) and np.isfinite(b[i])])
            half = t_ppf(0.975, len(d) - 1) * d.std(ddof=1) / np.sqrt(len(d))
            assert r["runs"] == len(d) and r["difference"] == pytest.approx(d.mean())
            assert r["ci95"] == pytest.approx([d.mean() - half, d.mean() + half])
        else:
            x, y = (
                np.array([v for v in a.values() if np.isfinite(v)]),
                np.array([v for v in b.values() if np.isfinite(v)]),
            )
            assert r["difference"] == pytest.approx(y.mean() - x.mean())
            assert r["ci95"][0] < r["difference"] < r["ci95"][1]
    md = (out / "report.md").read_text()
    assert "## Egress times against the baseline" in md and "50 % out" in md and "90 % out" in md
