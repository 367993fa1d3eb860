"""Imitation: the insider's moves, kept with the PPO shooter's own inputs, fitted into its actor."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from asi_design.core.errors import ConfigError, ModelError
from asi_design.policy.adapted import weights_sha256
from asi_design.policy.export import load_policy_state
from asi_design.policy.imitate import Demonstrations, ImitateConfig, collect, fit, imitate
from asi_design.policy.model import load_model
from asi_design.shooters.insider import InsiderShooter
from asi_design.shooters.ppo import PPOShooter
from asi_design.sim import SimConfig, run_episodes

STAGE3 = Path(__file__).resolve().parents[1] / "data" / "shooter_stage3"
CFG = SimConfig.preset("default", occupants_range=(20, 40), time_cap=40.0)


@pytest.fixture(scope="module")
def worlds():
    from asi_design.policy.train import training_worlds

    return training_worlds(2, curriculum="mixed")


@pytest.fixture(scope="module")
def base():
    return load_model(STAGE3)


def _records(recs):
    return [r.to_dict() for r in recs]


def test_the_teacher_driving_plays_its_own_episodes_and_every_step_is_kept(worlds, base):
    demos = collect(base, InsiderShooter(), worlds, CFG, runs=6, seed=3, n_envs=3)
    alone = run_episodes(worlds, InsiderShooter(), n_runs=6, seed=3, config=CFG, n_envs=3)
    assert demos.harm_rate == pytest.approx(np.mean([r.harm_rate for r in alone]))
    # one kept step per live env and step: the episodes' own lengths (steps taken) add up to it
    assert len(demos.actions) == sum(r.steps for r in alone) and demos.episodes == 6
    assert demos.inputs.shape == (len(demos.actions), base.obs_dim) and demos.inputs.dtype == np.float32
    assert set(np.unique(demos.actions)) <= set(range(5)) and len(np.unique(demos.actions)) >= 3


def test_the_student_driving_plays_as_the_ppo_shooter(worlds, base):
    demos = collect(base, InsiderShooter(), worlds, CFG, runs=4, seed=5, teacher_share=0.0, n_envs=4)
    ppo = run_episodes(worlds, PPOShooter(base), n_runs=4, seed=5, config=CFG, n_envs=4)
    assert demos.harm_rate == pytest.approx(np.mean([r.harm_rate for r in ppo]))
    assert len(demos.actions) == sum(r.steps for r in ppo)
    # the actions kept are still the teacher's: the fitted model copies those, not its own
    mixed = collect(base, InsiderShooter(), worlds, CFG, runs=4, seed=5, teacher_share=0.5, n_envs=4)
    assert mixed.harm_rate != demos.harm_rate or len(mixed.actions) != len(demos.actions)


def test_fitting_moves_the_actor_toward_the_teacher_and_leaves_the_critic(base):
    rng = np.random.default_rng(0)
    x = (base.obs_mean + rng.normal(size=(6000, base.obs_dim)) * np.sqrt(base.obs_var)).astype(np.float32)
    y = (x[:, 0] > base.obs_mean[0]).astype(np.int8) * 3  # forward or turn left, by the first input's sign
    full = {k: np.asarray(v) for k, v in load_policy_state(STAGE3).items()}
    data = [Demonstrations(inputs=x, actions=y, harm_rate=0.0, episodes=1)]
    policy, figures = fit(base, full, data, epochs=8, learning_rate=3e-3, batch_size=256, seed=0)
    assert figures["agreement"] > 0.95 > figures["agreement_before"]
    assert figures["loss"] < figures["loss_before"] / 3
    assert figures["samples"] == 6000 and figures["held_back"] == 300
    for key in full:
        same = np.array_equal(policy[key], full[key])
        assert same is (not key.startswith(("mlp_extractor.policy_net.", "action_net."))), key
    again, _ = fit(base, full, data, epochs=8, learning_rate=3e-3, batch_size=256, seed=0)
    assert all(np.array_equal(again[k], policy[k]) for k in policy)


def test_imitate_writes_a_model_train_can_start_from_the_same_each_time(tmp_path, worlds):
    cfg = ImitateConfig(epochs=(1, 2), runs=3, n_envs=3, batch_size=512, seed=4)
    path, rounds = imitate(STAGE3, InsiderShooter(), worlds, CFG, cfg, tmp_path / "a", record={"command": "test"})
    model = load_model(tmp_path / "a")
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["imitation"]["base"]["weights_sha256"] == weights_sha256(STAGE3)
    assert [r["teacher_share"] for r in rounds] == [1.0, 0.3] and [r["seed"] for r in rounds] == [4, 5]
    assert rounds[1]["samples"] == rounds[0]["steps"] + rounds[1]["steps"]  # the second fit uses both rounds
    assert meta["memory_map"] == load_model(STAGE3).meta["memory_map"] and model.obs_dim == 77
    assert weights_sha256(tmp_path / "a") != weights_sha256(STAGE3)
    imitate(STAGE3, InsiderShooter(), worlds, CFG, cfg, tmp_path / "b", record={"command": "test"})
    assert weights_sha256(tmp_path / "a") == weights_sha256(tmp_path / "b")
    # train --init-from goes on from it (a whole PPO policy, the critic kept), and its record says whence
    from asi_design.policy.config import TrainConfig
    from asi_design.policy.train import train

    cfg = TrainConfig.fine_tune(
        steps=1024,
        n_envs=16,
        n_steps=64,
        batch_size=512,
        layouts=2,
        seed=4,
        init_from=str(tmp_path / "a"),
        memory_map=True,
        memory_sight=True,
        memory_stairs=True,
    )
    done = train(cfg, tmp_path / "ppo", worlds=worlds, progress=False, command="pytest")
    start = json.loads(done.with_suffix(".json").read_text())["init_from"]
    assert start["weights_sha256"] == weights_sha256(tmp_path / "a")
    assert start["imitation"]["base"]["weights_sha256"] == weights_sha256(STAGE3)
    assert [r["round"] for r in start["imitation"]["rounds"]] == [1, 2]


def test_bad_settings_are_refused_in_one_line(tmp_path):
    with pytest.raises(ConfigError, match="one count of 1-1000 per round"):
        ImitateConfig(epochs=(2, 0))
    with pytest.raises(ConfigError, match="teacher_share"):
        ImitateConfig(teacher_share=1.5)
    no_critic = tmp_path / "m"
    no_critic.mkdir()
    for name in ("shooter.npz", "shooter.json", "shooter.pt"):
        (no_critic / name).write_bytes((STAGE3 / name).read_bytes())
    with pytest.raises(ModelError, match="no full policy"):
        imitate(no_critic, InsiderShooter(), [], CFG, ImitateConfig(), tmp_path / "out", record={})
