"""``asi-design imitate``: the command writes a model train can go on from, and refuses bad settings in one line."""

from __future__ import annotations

import json
from pathlib import Path

from asi_design.policy.adapted import weights_sha256
from asi_design.policy.model import load_model

STAGE3 = Path(__file__).resolve().parents[1] / "data" / "shooter_stage3"


def test_imitate_writes_the_taught_model_and_says_how_each_round_went(run_cli, tmp_path, monkeypatch):
    monkeypatch.setenv("ASI_DESIGN_SMOKE", "1")
    out = tmp_path / "taught"
    res = run_cli("imitate", "--init-from", STAGE3, "--runs", 3, "--layouts", 2, "--epochs", "1,1", "--out", out)
    assert res.code == 0, res.err
    assert "ASI_DESIGN_SMOKE is set" in res.err and "building 2 mixed layouts" in res.err
    assert res.out.count("round ") == 2 and "train --init-from" in res.out
    meta = json.loads((out / "shooter.json").read_text())
    rounds = meta["imitation"]["rounds"]
    assert [r["teacher_share"] for r in rounds] == [1.0, 0.3] and rounds[0]["episodes"] == 3
    assert meta["imitation"]["teacher"] == "insider" and meta["command"].startswith("asi-design imitate")
    assert meta["imitation"]["base"]["weights_sha256"] == weights_sha256(STAGE3)
    assert load_model(out).obs_dim == load_model(STAGE3).obs_dim
    assert (out / "shooter.policy.npz").exists()


def test_bad_settings_get_one_line_and_write_nothing(run_cli, tmp_path):
    out = tmp_path / "x"
    res = run_cli("imitate", "--curriculum", "mixd", "--out", out)
    assert res.code == 2 and "unknown curriculum 'mixd'" in res.err and "mixed" in res.err
    res = run_cli("imitate", "--curriculum", "mixed,buildings", "--layouts", "10", "--out", out)
    assert res.code != 0 and "one each" in res.err and len(res.err.strip().splitlines()) == 1
    res = run_cli("imitate", "--epochs", "3,0", "--out", out)
    assert res.code != 0 and "one count of 1-1000 per round" in res.err
    res = run_cli("imitate", "--teacher", "insidr", "--out", out)
    assert res.code != 0 and "insider" in res.err  # did you mean
    res = run_cli("imitate", "--init-from", tmp_path / "nowhere", "--out", out)
    assert res.code != 0 and "nowhere" in res.err
    assert not out.exists()
