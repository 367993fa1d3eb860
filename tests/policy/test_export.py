"""``asi-design export-model``: the shipped shooter as an SB3 zip that ``PPO.load`` opens and trains on.

Real stable-baselines3 throughout: the exported actor must give the shipped model's action
probabilities on real observations of the simulator, and ``learn`` must run on the batched
simulator and change both networks.
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from asi_design.policy.model import input_layout, load_model
from asi_design.policy.vecenv import ShooterVecEnv, with_policy_inputs


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    from asi_design.cli import main

    out = tmp_path_factory.mktemp("export")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["export-model", str(out), "--json"]) == 0
    told = json.loads(printed.getvalue())
    assert told == {
        "ok": True,
        "zip": str(out / "shooter_ppo.zip"),
        "vecnormalize": str(out / "vecnormalize.pkl"),
        "info": str(out / "export.json"),
        "policy": "ppo",
        "critic": "trained",
    }
    return out


def _probs(model: PPO, obs: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        dist = model.policy.get_distribution(torch.as_tensor(obs, dtype=torch.float32))
        return dist.distribution.probs.numpy().astype(np.float64)


def test_exported_actor_acts_as_the_shipped_model_and_goes_on_training(exported):
    shipped = load_model()
    layout = input_layout(shipped)  # the shipped model reads a memory: the env gives it, as export.json says
    inner = with_policy_inputs(ShooterVecEnv(n_envs=4, seed=5), frames=layout.frames, memory=layout.memory)
    venv = VecNormalize.load(str(exported / "vecnormalize.pkl"), inner)
    venv.training = False
    model = PPO.load(
        exported / "shooter_ppo.zip", env=venv, device="cpu", custom_objects={"n_steps": 16, "batch_size": 32}
    )
    assert model.observation_space == venv.observation_space and model.action_space.n == shipped.n_actions
    # real observations: a few steps of the simulator with the shipped model's own choices
    raw = [venv.venv.reset()]
    rng = np.random.default_rng(0)
    for _ in range(30):
        obs, _, _, _ = venv.venv.step(rng.integers(0, shipped.n_actions, 4))
        raw.append(obs)
    raw = np.concatenate(raw)
    assert raw.shape == (124, shipped.obs_dim) and raw.std() > 0
    ours = shipped.action_probs(raw)
    theirs = _probs(model, venv.normalize_obs(raw))
    assert np.abs(theirs - ours).max() < 1e-6
    assert np.abs(ours - ours.mean(0)).max() > 0.05  # the probabilities do depend on what the shooter sees

    critic = {k: v.clone() for k, v in model.policy.state_dict().items() if "value" in k}
    actor = {k: v.clone() for k, v in model.policy.state_dict().items() if "policy_net" in k or "action_net" in k}
    venv.training = True
    model.learn(64)  # 4 envs x 16 steps: one rollout, one round of updates
    assert model.num_timesteps == 64
    after = model.policy.state_dict()
    assert any(not torch.equal(after[k], v) for k, v in critic.items())
    assert any(not torch.equal(after[k], v) for k, v in actor.items())


def test_export_says_what_it_holds(exported, run_cli, tmp_path):
    info = json.loads((exported / "export.json").read_text())
    shipped = load_model()
    assert info["policy"] == "ppo" and info["load"] == "stable_baselines3.PPO"
    # the shipped model keeps its critic (shooter.policy.npz), so the export is whole
    assert info["critic"].startswith("trained") and info["model"]["hidden"] == shipped.meta["hidden"]
    assert info["model"]["frame_stack"] == 1 and info["model"]["obs_dim"] == shipped.obs_dim
    assert info["model"]["memory_map"] == shipped.meta["memory_map"]
    assert any("with_policy_inputs(" in line for line in info["usage"])
    assert info["normaliser"]["mean"] == pytest.approx(shipped.obs_mean.tolist())
    assert sorted(p.name for p in exported.iterdir()) == sorted(info["files"])
    res = run_cli("export-model", "--out", tmp_path / "x", "--policy", "recurent_ppo")
    assert res.code == 2 and len(res.err_lines) == 1 and "unknown policy class 'recurent_ppo'" in res.err
    res = run_cli("export-model", "--model", tmp_path / "nothing-here", "--out", tmp_path / "y")
    assert res.code in (2, 4) and len(res.err_lines) == 1 and "nothing-here" in res.err
    assert not (tmp_path / "y").exists()


def test_a_model_that_kept_its_actor_only_exports_with_a_fresh_critic(tmp_path):
    """The models shipped before the 40 M-step one kept the actor only: their export says so."""
    import shutil

    from asi_design.cli import main
    from asi_design.policy.model import shipped_model_path

    src = shipped_model_path().parent
    for name in ("shooter.npz", "shooter.pt", "shooter.json"):  # not shooter.policy.npz
        shutil.copy(src / name, tmp_path / name)
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["export-model", str(tmp_path / "out"), "--model", str(tmp_path), "--json"]) == 0
    assert json.loads(printed.getvalue())["critic"] == "fresh"
    assert json.loads((tmp_path / "out" / "export.json").read_text())["critic"].startswith("fresh")
