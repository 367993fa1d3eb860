"""``--adapt STEPS``: the learned shooter fine-tuned with real SB3 PPO on the site before the runs.

Tiny budgets (a few hundred to ~2k steps on the small plan): the model is written and loads,
the runs use it (the store records its folder and fingerprint, and its runs differ from the
shipped model's), the report names it, two adaptations with the same seed and steps have the
same weights, a rerun reuses it, other settings are refused until ``--restart``, bad values get
one line, and ``--shooters`` puts ``ppo-adapted`` beside the others on compare, batch and study.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from asi_design.policy.adapted import read_adaptation, weights_sha256
from asi_design.policy.model import load_model
from asi_design.shooters.registry import check_shooter
from tests.conftest import cli_imports


def _rows(path) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    with open(path, encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            out.setdefault(r["variant"], []).append(r)
    return {k: sorted(v, key=lambda r: int(r["run_index"])) for k, v in out.items()}


def test_evaluate_adapts_saves_uses_names_and_reuses_the_model(run_cli, small_yaml, tmp_path):
    out = tmp_path / "r"
    args = ("evaluate", small_yaml, "--runs", 6, "--seed", 3, "--out", out)
    res = run_cli(*args, "--adapt", "1500")
    assert res.code == 0, res.err
    folder = out / "ppo-adapted"
    info = json.loads((folder / "adapt.json").read_text())
    assert "adapting ppo to 1 world for 1,500 steps" in res.err and "steps/s" in res.err

    # written, in the safe format, and loadable; not the shipped weights any more
    model = load_model(folder)
    shipped = load_model()
    assert {p.name for p in folder.iterdir()} >= {"shooter.npz", "shooter.json", "adapt.json"}
    assert not any(p.suffix == ".pkl" for p in folder.iterdir())
    assert model.meta["adapted"]["settings"]["steps"] == 1500 and model.meta["adapted"]["settings"]["seed"] == 3
    assert info["trained_steps"] >= 1500 and info["trained_steps"] == model.meta["steps"]
    assert info["weights_sha256"] == weights_sha256(folder)
    changed = [not np.array_equal(a, b) for (a, _), (b, _) in zip(model.layers, shipped.layers)]
    assert any(changed)

    # the runs used it: the store's configuration names its folder and fingerprint, and runs differ from ppo's
    data = json.loads((out / "results.json").read_text())
    (variant,) = data["config"]["variants"]
    assert variant["shooter"] == str(folder) and variant["shooter_id"] == check_shooter(str(folder))
    assert variant["shooter_id"] != check_shooter("ppo")
    plain = tmp_path / "plain"
    assert run_cli("evaluate", small_yaml, "--runs", 6, "--seed", 3, "--out", plain).code == 0
    ours, theirs = _rows(out / "runs.csv")["small"], _rows(plain / "runs.csv")["small"]
    assert [r["seed"] for r in ours] == [r["seed"] for r in theirs]  # the same incidents ...
    fields = ("harm_rate", "evacuation_rate", "duration", "steps", "total_reward", "time_to_first_harm")
    assert set(fields) <= set(ours[0])
    assert any(a[f] != b[f] for a, b in zip(ours, theirs) for f in fields)  # ... played differently

    # the report names it: base model, steps, seed, training time, weights hash
    rec = data["adapted_shooter"]
    assert rec["base"] == "ppo" and rec["steps"] == 1500 and rec["seed"] == 3 and rec["model"] == "ppo-adapted/"
    assert rec["weights_sha256"] == info["weights_sha256"] and rec["train_wall_s"] == info["train_wall_s"] > 0
    md = (out / "report.md").read_text()
    assert "Shooter adapted to this site" in md and info["weights_sha256"] in md
    assert f"{info['trained_steps']:,} steps (1,500 asked)" in md and "seed 3" in md
    assert info["weights_sha256"] in (out / "report.html").read_text()

    # a rerun reuses it (no training, same record) and resumes the runs
    again = run_cli(*args, "--adapt", "1500")
    assert again.code == 0 and "reusing the adapted shooter" in again.err and "0 new runs" in again.err
    assert json.loads((folder / "adapt.json").read_text()) == info
    # other settings: refused in one line, nothing touched; --restart trains again
    other = run_cli(*args, "--adapt", "1200")
    assert (
        other.code != 0 and len(other.err_lines) == 1 and "--restart" in other.err and "steps 1500 -> 1200" in other.err
    )
    assert json.loads((folder / "adapt.json").read_text()) == info
    redone = run_cli(*args, "--adapt", "1200", "--restart")
    assert redone.code == 0, redone.err
    assert json.loads((folder / "adapt.json").read_text())["steps"] == 1200


def test_same_seed_and_steps_give_the_same_weights(run_cli, small_yaml, tmp_path):
    hashes = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        res = run_cli(
            "evaluate", small_yaml, "--runs", 1, "--seed", seed, "--adapt", 700, "--out", tmp_path / name, "--quiet"
        )
        assert res.code == 0, res.err
        hashes[name] = weights_sha256(tmp_path / name / "ppo-adapted")
        assert read_adaptation(tmp_path / name / "ppo-adapted")["weights_sha256"] == hashes[name]
    assert hashes["a"] == hashes["b"] != hashes["c"]
    assert (
        load_model(tmp_path / "a" / "ppo-adapted").meta["adapted"]["settings_hash"]
        == load_model(tmp_path / "b" / "ppo-adapted").meta["adapted"]["settings_hash"]
    )

    # reusing it loads neither torch nor SB3 (a resumed report costs no training imports)
    assert cli_imports(
        "evaluate", small_yaml, "--runs", 1, "--seed", 1, "--adapt", 700, "--quiet", "--out", tmp_path / "b"
    ) == (0, False, False)

    # weights changed after training are not reused silently
    npz = tmp_path / "a" / "ppo-adapted" / "shooter.npz"
    with np.load(npz) as data:
        arrays = {k: data[k].copy() for k in data.files}
    arrays["0.bias"][0] += 1.0
    np.savez(npz, **arrays)
    res = run_cli("evaluate", small_yaml, "--runs", 1, "--seed", 1, "--adapt", 700, "--out", tmp_path / "a")
    assert res.code != 0 and len(res.err_lines) == 1 and "weights differ" in res.err and "--restart" in res.err


@pytest.mark.parametrize(
    "value, says",
    [
        ("0", "64 to 50,000,000"),
        ("-5", "training steps"),
        ("lots", "200k"),
        ("1e12", "200k"),
        ("60M", "64 to 50,000,000"),
        ("1.5", "64 to"),
    ],
)
def test_bad_steps_are_one_line(run_cli, small_yaml, tmp_path, value, says):
    res = run_cli("evaluate", small_yaml, "--runs", 2, "--out", tmp_path / "x", f"--adapt={value}")
    assert res.code == 2 and len(res.err_lines) == 1 and says in res.err
    assert not (tmp_path / "x").exists()


def test_adapt_needs_a_learned_shooter_and_ppo_adapted_needs_adapt(run_cli, small_yaml, tmp_path):
    res = run_cli("evaluate", small_yaml, "--runs", 2, "--out", tmp_path / "g", "--shooter", "greedy", "--adapt", 500)
    assert res.code != 0 and len(res.err_lines) == 1 and "scripted" in res.err
    res = run_cli("evaluate", small_yaml, "--runs", 2, "--out", tmp_path / "h", "--shooters", "greedy,ppo-adapted")
    assert res.code != 0 and len(res.err_lines) == 1 and "add --adapt" in res.err
    assert not (tmp_path / "g" / "ppo-adapted").exists() and not (tmp_path / "h").exists()


def test_shooters_put_the_adapted_model_beside_the_shipped_one(run_cli, small_yaml, tmp_path):
    out = tmp_path / "env"
    res = run_cli(
        "evaluate", small_yaml, "--runs", 4, "--out", out, "--adapt", "600", "--shooters", "greedy,ppo,oracle"
    )
    assert res.code == 0, res.err
    data = json.loads((out / "results.json").read_text())
    env = data["envelope"]
    assert (
        env["labels"]
        == [r["label"] for r in env["designs"][0]["shooters"]]
        == ["greedy", "ppo", "ppo-adapted", "oracle"]
    )
    assert env["designs"][0]["main"] == str(out / "ppo-adapted")
    rows = _rows(out / "runs.csv")
    assert set(rows) == {"small", "small [greedy]", "small [ppo]", "small [oracle]"}
    assert [r["seed"] for r in rows["small"]] == [r["seed"] for r in rows["small [ppo]"]]
    assert "fine-tuned on this site" in (out / "report.md").read_text()


def test_compare_batch_and_study_adapt_on_every_world(run_cli, small_yaml, tmp_path):
    other = tmp_path / "other.yaml"
    other.write_text(small_yaml.read_text().replace("width: 1.0}", "width: 2.0}", 1))
    res = run_cli("compare", small_yaml, other, "--runs", 2, "--adapt", "500", "--out", tmp_path / "c")
    assert res.code == 0, res.err
    data = json.loads((tmp_path / "c" / "results.json").read_text())
    assert data["adapted_shooter"]["worlds"] == 2
    assert {v["shooter"] for v in data["variants"]} == {str(tmp_path / "c" / "ppo-adapted")}
    assert "Shooter adapted to this site" in (tmp_path / "c" / "report.md").read_text()

    bf = tmp_path / "batch.yaml"
    bf.write_text(
        f"asi_batch: 1\nname: two\nbase: {small_yaml.name}\nruns: 2\nvariants:\n"
        "  - {name: base}\n  - {name: closed, blocked: [exit-1], shooter: greedy}\n"
    )
    res = run_cli("batch", bf, "--adapt", "500", "--out", tmp_path / "b")
    assert res.code == 0, res.err
    data = json.loads((tmp_path / "b" / "results.json").read_text())
    shooters = {v["name"]: v["shooter"] for v in data["variants"]}
    assert shooters == {"base": str(tmp_path / "b" / "ppo-adapted"), "closed": "greedy"}  # a named shooter stays
    assert data["adapted_shooter"]["worlds"] == 2  # the plan and its variant with exit-1 blocked

    res = run_cli(
        "study", "exits", small_yaml, "--blocked", "0-1", "--runs", 2, "--adapt", "500", "--out", tmp_path / "s"
    )
    assert res.code == 0, res.err
    data = json.loads((tmp_path / "s" / "results.json").read_text())
    assert data["adapted_shooter"]["worlds"] == 2 and "Shooter adapted" in (tmp_path / "s" / "report.md").read_text()
