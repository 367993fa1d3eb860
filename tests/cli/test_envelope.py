"""``--shooters``: every design against each shooter on the same runs, side by side in the report.

Checks the numbers against ``runs.csv`` (the store's own rows), the pairing (every shooter's run
``i`` has the same key), that the main sections are exactly what the command gives without
``--shooters``, resume and refusal, and the same on compare, batch and study.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from asi_design.analysis.envelope import harm_ratio


def _rows(path) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    with open(path, encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            out.setdefault(r["variant"], []).append(r)
    return {k: sorted(v, key=lambda r: int(r["run_index"])) for k, v in out.items()}


def _harm(rows) -> np.ndarray:
    return np.array([100 * float(r["harm_rate"]) for r in rows])


def test_evaluate_with_shooters_shows_them_side_by_side(run_cli, small_yaml, tmp_path):
    out = tmp_path / "env"
    args = ("evaluate", small_yaml, "--runs", 8, "--seed", 2, "--out", out)
    res = run_cli(*args, "--shooters", "greedy,ppo,oracle")
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    env = data["envelope"]
    assert env["shooters"] == ["greedy", "ppo", "oracle"] and env["reference"] == "oracle" and env["learned"] == ["ppo"]
    (design,) = env["designs"]
    assert design["design"] == "small" and design["main"] == "ppo"
    assert [v["name"] for v in data["variants"]] == ["small"]  # the main sections: the design with its main shooter
    rows = _rows(out / "runs.csv")
    assert set(rows) == {"small", "small [greedy]", "small [oracle]"}
    keys = {name: [r["seed"] for r in rs] for name, rs in rows.items()}
    assert keys["small"] == keys["small [greedy]"] == keys["small [oracle]"]  # the same incidents
    by = {r["shooter"]: r for r in design["shooters"]}
    for shooter, variant in (("greedy", "small [greedy]"), ("ppo", "small"), ("oracle", "small [oracle]")):
        assert by[shooter]["variant"] == variant and by[shooter]["runs"] == 8
        assert by[shooter]["harm_rate"]["mean"] == pytest.approx(_harm(rows[variant]).mean())
        evac = np.array([100 * float(r["evacuation_rate"]) for r in rows[variant]])
        assert by[shooter]["evacuation_rate"]["mean"] == pytest.approx(evac.mean())
        assert sum(
            by[shooter][k]["mean"] for k in ("evacuation_rate", "harm_rate", "sheltered_rate", "in_building_rate")
        ) == pytest.approx(100.0)
    ratio = by["ppo"]["harm_vs_reference"]
    assert ratio["ratio"] == pytest.approx(_harm(rows["small"]).mean() / _harm(rows["small [oracle]"]).mean())
    assert ratio["ci95"][0] <= ratio["ratio"] <= ratio["ci95"][1]
    assert by["oracle"]["harm_rate"]["mean"] > by["greedy"]["harm_rate"]["mean"]
    html = (out / "report.html").read_text()
    assert "vulnerability envelope" in html and "harm / oracle&#x27;s" in html
    section = html[html.index("the vulnerability envelope</h2>") :]
    section = section[: section.index("</table>")]
    for shooter in ("greedy", "ppo", "oracle"):  # the side-by-side table: one row per shooter, the store's numbers
        e, h = by[shooter]["evacuation_rate"], by[shooter]["harm_rate"]
        assert (
            f"<tr><td>{shooter}</td><td>{e['mean']:.2f} ± {e['sd']:.2f}</td><td>[{e['ci95'][0]:.2f}, "
            f"{e['ci95'][1]:.2f}]</td><td>{h['mean']:.2f} ± {h['sd']:.2f}</td>"
        ) in section
    assert section.index("<td>greedy</td>") < section.index("<td>ppo</td>") < section.index("<td>oracle</td>")
    assert f"harms {ratio['ratio']:.2f} times as many people as the fully informed <code>oracle</code>" in html
    assert "against each shooter (same runs):" in res.out and "leaves" in res.out
    assert "<img" in html and (out / "figures" / "envelope.png").exists()

    # the main sections are the plain evaluate's, run by run
    plain = tmp_path / "plain"
    assert run_cli("evaluate", small_yaml, "--runs", 8, "--seed", 2, "--out", plain).code == 0
    assert _rows(plain / "runs.csv")["small"] == rows["small"]
    assert json.loads((plain / "results.json").read_text())["variants"] == data["variants"]

    again = run_cli(*args, "--shooters", "greedy,ppo,oracle")
    assert again.code == 0 and "0 new runs" in again.err and again.out == res.out
    refused = run_cli(*args, "--shooters", "greedy,oracle")  # another envelope: another configuration
    assert refused.code == 6 and "--restart" in refused.err


def test_shooters_errors_are_one_line_before_anything_is_written(run_cli, small_yaml, tmp_path):
    out = tmp_path / "bad"
    res = run_cli("evaluate", small_yaml, "--runs", 2, "--out", out, "--shooters", "greedy,oracel")
    assert res.code == 2 and len(res.err_lines) == 1 and "did you mean 'oracle'" in res.err
    res = run_cli("evaluate", small_yaml, "--runs", 2, "--out", out, "--shooters", "greedy")
    assert res.code == 2 and "at least two shooters" in res.err
    assert not out.exists()


def test_compare_independent_with_shooters_pairs_shooters_within_each_design(run_cli, small_yaml, tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text(small_yaml.read_text().replace("width: 1.0}", "width: 2.0}", 1))  # a wider door
    out = tmp_path / "cmp"
    res = run_cli(
        "compare",
        small_yaml,
        other,
        "--runs",
        6,
        "--independent",
        "--shooter",
        "greedy",
        "--shooters",
        "random,greedy,oracle",
        "--out",
        out,
    )
    assert res.code == 0, res.err
    rows = _rows(out / "runs.csv")
    keys = {name: [r["seed"] for r in rs] for name, rs in rows.items()}
    assert keys["small"] == keys["small [random]"] == keys["small [oracle]"]
    assert keys["other"] == keys["other [oracle]"] and keys["other"] != keys["small"]  # independent designs
    data = json.loads((out / "results.json").read_text())
    assert data["comparison"]["baseline"] == "small" and [v["name"] for v in data["variants"]] == ["small", "other"]
    env = data["envelope"]
    assert [d["main"] for d in env["designs"]] == ["greedy", "greedy"]
    assert "overall" in env and env["overall"]["oracle"]["harm_vs_reference"] == pytest.approx(1.0)
    assert "greedy (main)" in (out / "report.md").read_text()


def test_batch_and_study_take_shooters(run_cli, small_yaml, tmp_path):
    bf = tmp_path / "batch.yaml"
    bf.write_text(
        f"asi_batch: 1\nname: two\nbase: {small_yaml.name}\nruns: 4\nvariants:\n"
        "  - {name: base}\n  - {name: closed, blocked: [exit-1], shooter: oracle}\n"
    )
    res = run_cli("batch", bf, "--shooters", "greedy,oracle", "--out", tmp_path / "b")
    assert res.code == 0, res.err
    env = json.loads((tmp_path / "b" / "results.json").read_text())["envelope"]
    assert {d["design"]: d["main"] for d in env["designs"]} == {"base": "greedy", "closed": "oracle"}
    res = run_cli(
        "study",
        "exits",
        small_yaml,
        "--blocked",
        "0-1",
        "--runs",
        4,
        "--shooter",
        "greedy",
        "--shooters",
        "greedy,oracle",
        "--out",
        tmp_path / "s",
    )
    assert res.code == 0, res.err
    data = json.loads((tmp_path / "s" / "results.json").read_text())
    assert [d["design"] for d in data["envelope"]["designs"]] == ["full access", "no exit-1"]
    assert len(data["variants"]) == 2 and "x 2 shooters" in res.err


def test_harm_ratio_is_the_ratio_of_means_with_a_paired_interval():
    b = np.array([10.0, 20.0, 30.0, 40.0])
    exact = harm_ratio(2 * b, b)  # every run exactly twice as bad: no doubt about the ratio
    assert exact["ratio"] == pytest.approx(2.0) and exact["ci95"] == pytest.approx([2.0, 2.0])
    rng = np.random.default_rng(0)
    a = b + rng.normal(0, 5, b.size)
    r = harm_ratio(a, b)
    R = a.mean() / b.mean()
    var = (a.var(ddof=1) - 2 * R * np.cov(a, b)[0, 1] + R * R * b.var(ddof=1)) / (b.size * b.mean() ** 2)
    assert r["ratio"] == pytest.approx(R)
    assert r["ci95"][1] - r["ratio"] == pytest.approx(3.182446 * np.sqrt(var), rel=1e-5)  # t(0.975, 3)
    assert harm_ratio(a, np.zeros(4)) is None
