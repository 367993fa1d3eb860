"""The PPO shooter: real stable-baselines3 training, safe model files, reproducible actions.

A model is a ``.pt`` (torch, for training), an ``.npz`` (numpy, what the shooter runs on) and
a ``.json``; both binary files are read without unpickling, and the numpy network gives
torch's probabilities.
"""

from __future__ import annotations

import csv
import json
import pickle
import shutil
import zipfile

import numpy as np
import pytest
import torch
from stable_baselines3.common.utils import LinearSchedule

from asi_design.core.errors import ModelError
from asi_design.policy.model import load_model, save_model, shipped_model_path
from asi_design.policy.torch_model import load_torch_model, write_arrays
from asi_design.policy.train import TrainConfig, train, training_sim_config, training_worlds
from asi_design.shooters import get_shooter
from asi_design.shooters.ppo import PPOShooter
from asi_design.sim import SimConfig, run_episodes
from asi_design.sim.config import STUDY_EPISODE_RULES
from tests.conftest import cli_imports

#: the episode the shooter was trained in (the study's: exterior wall and 20 s without a target end it)
TRAINED = SimConfig.preset("default", **STUDY_EPISODE_RULES)


@pytest.fixture(scope="module")
def worlds():
    return training_worlds(4, seed=0)


@pytest.fixture(scope="module")
def trained(tmp_path_factory, worlds):
    out = tmp_path_factory.mktemp("ppo")
    # The study's short episodes: 20,480 steps of 64 envs end many of them (a whole incident is 3,000 steps).
    cfg = TrainConfig(
        steps=20_480,
        n_envs=64,
        n_steps=64,
        batch_size=1024,
        layouts=4,
        summary_every=4096,
        checkpoint_every=8192,
        seed=3,
        episode="study",
    )
    train(cfg, out, worlds=worlds, progress=False, command="pytest")
    return out


@pytest.mark.slow
def test_tiny_training_beats_random_on_reward(trained, worlds):
    ppo = run_episodes(worlds, PPOShooter(path=trained), n_runs=96, seed=11, config=TRAINED)
    rnd = run_episodes(worlds, get_shooter("random"), n_runs=96, seed=11, config=TRAINED)
    r_ppo = np.mean([r.total_reward for r in ppo])
    r_rnd = np.mean([r.total_reward for r in rnd])
    assert r_ppo > r_rnd + 1.0, (r_ppo, r_rnd)


def test_training_learns_in_the_presets_incident_or_on_request_in_the_studys_episode():
    for preset in ("default", "paper"):
        sim = training_sim_config(TrainConfig(preset=preset, episode="study"))
        assert (sim.exterior_wall_ends, sim.no_target_timeout, sim.response_time) == (True, 20.0, None)
        assert sim.harm_needs_sight == SimConfig.preset(preset).harm_needs_sight  # the preset's harm rule stays
        assert sim.occupants_range == TrainConfig().occupants_range
    sim = training_sim_config(TrainConfig())  # the shipped model's: the default preset's own incident
    own = SimConfig.preset("default")
    assert (sim.exterior_wall_ends, sim.no_target_timeout, sim.response_time) == (
        own.exterior_wall_ends,
        own.no_target_timeout,
        own.response_time,
    )
    assert own.response_time == 300.0 and own.exterior_wall_ends is False
    assert sim.occupants_range == TrainConfig().occupants_range


def test_training_writes_curve_checkpoints_and_metadata(trained):
    meta = json.loads((trained / "shooter.json").read_text())
    assert meta["steps"] >= 20_480 and meta["seed"] == 3 and meta["command"] == "pytest"
    assert meta["sim_config"]["exterior_wall_ends"] is True and meta["sim_config"]["no_target_timeout"] == 20.0
    assert meta["versions"]["stable_baselines3"]
    assert len(meta["obs_mean"]) == meta["obs_dim"]
    rows = (trained / "progress.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 20_480 // 4096  # header + one summary per 4,096 steps
    assert rows[0] == "step,episodes,mean_reward,harm_rate,ent_coef,learning_rate,wall_s,steps_per_s"
    _assert_schedules(
        trained,
        TrainConfig(
            steps=20_480,
            n_envs=64,
            n_steps=64,
            batch_size=1024,
            layouts=4,
            summary_every=4096,
            checkpoint_every=8192,
            seed=3,
            episode="study",
        ),
    )
    assert (trained / "learning_curve.png").stat().st_size > 1000
    assert len(list((trained / "checkpoints").glob("step-*.pt"))) == 2
    assert (trained / "shooter.pt").stat().st_size < 5_000_000


def test_resume_continues_from_checkpoint(trained, worlds, tmp_path):
    shutil.copytree(trained / "checkpoints", tmp_path / "checkpoints")
    cfg = TrainConfig(
        steps=24_576,
        n_envs=64,
        n_steps=64,
        batch_size=1024,
        layouts=4,
        summary_every=4096,
        checkpoint_every=8192,
        seed=3,
        episode="study",
    )
    train(cfg, tmp_path, worlds=worlds, resume=True, progress=False)
    meta = json.loads((tmp_path / "shooter.json").read_text())
    # resumed at 16,384 (newest checkpoint), so only 8,192 more steps were run
    assert meta["steps"] == 24_576
    rows = (tmp_path / "progress.csv").read_text().strip().splitlines()
    assert [int(r.split(",")[0]) for r in rows[1:]] == [20_480, 24_576]
    # the schedules go on from the checkpoint: its first rollout is at 16,384 of 24,576 steps, not at 0
    _assert_schedules(tmp_path, cfg)


def _assert_schedules(out, cfg: TrainConfig) -> None:
    """Each summary row's learning rate and entropy coefficient are SB3's ``LinearSchedule`` over the
    whole run at the start of the rollout the row closes (one rollout per row: 64 envs x 64 steps)."""
    lr = LinearSchedule(cfg.learning_rate, cfg.learning_rate_final, 1.0)
    ent = LinearSchedule(cfg.ent_coef, cfg.ent_coef_final, 1.0)
    rollout = cfg.n_envs * cfg.n_steps
    for row in csv.DictReader((out / "progress.csv").open()):
        remaining = 1.0 - (int(row["step"]) - rollout) / cfg.steps
        assert float(row["learning_rate"]) == lr(remaining) and float(row["ent_coef"]) == round(ent(remaining), 6), row


def test_save_load_gives_identical_actions(trained, tmp_path, worlds):
    m = load_torch_model(trained)
    full = dict(m.net.state_dict().items())
    save_model(
        tmp_path / "copy.pt",
        policy_state=full,
        obs_mean=m.obs_mean,
        obs_var=m.obs_var,
        meta={k: v for k, v in m.meta.items() if k not in ("obs_mean", "obs_var")},
    )
    obs = np.random.default_rng(0).normal(size=(50, m.obs_dim)).astype(np.float32)
    a = load_model(trained).action_probs(obs)
    b = load_model(tmp_path / "copy.pt").action_probs(obs)
    assert np.array_equal(a, b)
    r1 = run_episodes(worlds, PPOShooter(path=trained), n_runs=8, seed=5, config=TRAINED)
    r2 = run_episodes(worlds, PPOShooter(path=tmp_path / "copy.pt"), n_runs=8, seed=5, n_envs=3, config=TRAINED)
    assert [r.to_dict() for r in r1] == [r.to_dict() for r in r2]


class _Payload:
    def __reduce__(self):
        return (print, ("pwned",))


def test_model_with_pickle_payload_is_refused(trained, tmp_path, capsys):
    shutil.copy(trained / "shooter.json", tmp_path / "shooter.json")
    torch.save({"0.weight": torch.zeros(2), "evil": _Payload()}, tmp_path / "shooter.pt")
    with pytest.raises(ModelError, match="refused to load"):
        load_torch_model(tmp_path)
    assert "pwned" not in capsys.readouterr().out


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")  # torch notes the raw pickle it refuses
@pytest.mark.parametrize("damage", ["missing_json", "garbage_pt", "wrong_shape", "raw_pickle"])
def test_damaged_models_give_one_line_errors(trained, tmp_path, damage):
    shutil.copy(trained / "shooter.pt", tmp_path / "shooter.pt")
    shutil.copy(trained / "shooter.json", tmp_path / "shooter.json")
    if damage == "missing_json":
        (tmp_path / "shooter.json").unlink()
    elif damage == "garbage_pt":
        (tmp_path / "shooter.pt").write_bytes(b"\x00garbage" * 10)
    elif damage == "wrong_shape":
        meta = json.loads((tmp_path / "shooter.json").read_text())
        meta["hidden"] = [64, 64]
        (tmp_path / "shooter.json").write_text(json.dumps(meta))
    else:
        (tmp_path / "shooter.pt").write_bytes(pickle.dumps({"a": 1}))
    with pytest.raises(ModelError) as info:
        load_torch_model(tmp_path)
    assert "\n" not in str(info.value) and str(tmp_path) in str(info.value)


# --- the numpy side: the .npz the shooter runs on -----------------------------------------------------------


def _shipped_copy(tmp_path, *, npz: bool = True):
    src = shipped_model_path()
    for suffix in (".pt", ".json") + ((".npz",) if npz else ()):
        shutil.copy(src.with_suffix(suffix), tmp_path / f"shooter{suffix}")
    return tmp_path


def _observations(model_path, n_runs: int = 6):
    """Real sensor readings from a run of the office, plus wide random ones (clipped by the normaliser)."""
    from asi_design.io.registry import load_plan
    from asi_design.world.build import build_world
    from tests.conftest import build_small_plan

    shooter = PPOShooter(path=model_path)
    seen = []
    model = shooter.model

    class _Recorder:  # what the network reads: the sensor and, for a model with memory, the memory after it
        def action_probs(self, obs):
            seen.append(np.array(obs, copy=True))
            return model.action_probs(obs)

    shooter.model = _Recorder()
    run_episodes(
        [build_world(build_small_plan()), build_world(load_plan("layouts/office.yaml"))], shooter, n_runs=n_runs, seed=2
    )
    real = np.concatenate(seen)
    rng = np.random.default_rng(0)
    wide = (rng.normal(size=(10_000, real.shape[1])) * real.std(axis=0) * 3 + real.mean(axis=0)).astype(np.float32)
    return np.concatenate([real, wide])


@pytest.mark.parametrize("which", ["shipped", "trained"])
def test_numpy_probabilities_equal_torch_within_1e6(which, trained):
    path = None if which == "shipped" else trained
    obs = _observations(path)
    assert len(obs) > 11_000
    p_np = load_model(path).action_probs(obs)
    p_torch = load_torch_model(path).action_probs(obs)
    assert p_np.shape == p_torch.shape == (len(obs), 5)
    assert np.abs(p_np - p_torch).max() < 1e-6
    assert np.allclose(p_np.sum(axis=1), 1.0, atol=1e-12)
    assert p_np.argmax(axis=1).tolist() == p_torch.argmax(axis=1).tolist()


def test_numpy_and_torch_shooters_play_the_same_episodes(trained, worlds):
    """Sampled actions agree: a flip needs a uniform within ~1e-7 of a cumulative probability."""
    cfg = SimConfig(time_cap=90.0)  # 900 decisions in each of 8 envs: torch's per-step cost is the test's time
    a = run_episodes(worlds, PPOShooter(path=trained), n_runs=8, seed=7, config=cfg)
    b = run_episodes(worlds, PPOShooter(model=load_torch_model(trained)), n_runs=8, seed=7, config=cfg)
    assert sum(r.steps for r in a) > 4000  # long enough for a flip to show
    assert [r.to_dict() for r in a] == [r.to_dict() for r in b]


def test_training_writes_the_arrays_of_its_tensors(trained):
    m, t = load_model(trained), load_torch_model(trained)
    state = t.net.state_dict()
    for name, arr in m.arrays().items():
        if name.startswith("obs_"):
            assert np.array_equal(arr, np.asarray(m.meta[name], np.float32))
        else:
            assert arr.dtype == np.float32 and np.array_equal(arr, state[name].numpy()), name


def test_write_arrays_converts_a_model_saved_before_the_npz(tmp_path):
    _shipped_copy(tmp_path, npz=False)
    with pytest.raises(ModelError, match="torch_model"):
        load_model(tmp_path)
    assert write_arrays(tmp_path) == tmp_path / "shooter.npz"
    obs = np.random.default_rng(1).normal(size=(64, load_model().obs_dim)).astype(np.float32)
    assert np.array_equal(load_model(tmp_path).action_probs(obs), load_model().action_probs(obs))


def test_npz_with_a_pickle_payload_is_refused(tmp_path, capsys):
    _shipped_copy(tmp_path)
    with np.load(tmp_path / "shooter.npz") as f:
        arrays = dict(f)
    arrays["0.bias"] = np.array([_Payload()], dtype=object)
    np.savez(tmp_path / "shooter.npz", **arrays)  # numpy pickles object arrays
    with pytest.raises(ModelError, match="refused to load"):
        load_model(tmp_path)
    assert "pwned" not in capsys.readouterr().out


@pytest.mark.parametrize(
    "damage",
    [
        "missing",
        "missing_both",
        "garbage",
        "truncated",
        "raw_pickle",
        "wrong_shape",
        "missing_layer",
        "nan",
        "other_normaliser",
    ],
)
def test_damaged_npz_gives_one_line_errors(tmp_path, damage):
    _shipped_copy(tmp_path)
    npz = tmp_path / "shooter.npz"
    with np.load(npz) as f:
        arrays = dict(f)
    expect = {
        "missing": "torch_model",
        "missing_both": "not found",
        "garbage": "not an .npz",
        "truncated": "unreadable",
        "raw_pickle": "not an .npz",
        "wrong_shape": "2.weight",
        "missing_layer": r"missing \['4.bias'\]",
        "nan": "finite",
        "other_normaliser": "different models",
    }[damage]
    if damage == "missing":
        npz.unlink()
    elif damage == "missing_both":
        npz.unlink()
        (tmp_path / "shooter.pt").unlink()
    elif damage == "garbage":
        npz.write_bytes(b"\x00garbage" * 10)
    elif damage == "truncated":
        npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2] + npz.read_bytes()[-200:])
        assert zipfile.is_zipfile(npz)  # the directory survives, a member is cut
    elif damage == "raw_pickle":
        npz.write_bytes(pickle.dumps({"a": 1}))
    else:
        if damage == "wrong_shape":
            arrays["2.weight"] = arrays["2.weight"][:64]
        elif damage == "missing_layer":
            del arrays["4.bias"]
        elif damage == "nan":
            arrays["0.weight"][3, 3] = np.nan
        else:
            arrays["obs_mean"] = arrays["obs_mean"] + 1.0
        np.savez(npz, **arrays)
    with pytest.raises(ModelError, match=expect) as info:
        load_model(tmp_path)
    assert "\n" not in str(info.value) and str(tmp_path) in str(info.value)


def test_evaluating_with_the_ppo_shooter_never_imports_torch(small_yaml, tmp_path):
    assert cli_imports(
        "evaluate", small_yaml, "--shooter", "ppo", "--runs", 4, "--quiet", "--out", tmp_path / "rep"
    ) == (0, False, False)
    runs = json.loads((tmp_path / "rep" / "results.json").read_text())["variants"][0]
    assert runs["shooter"] == "ppo" and runs["metrics"]["evacuation_rate"]["n"] == 4


def test_training_keeps_the_whole_policy_and_exports_it_with_its_critic(trained, tmp_path):
    from stable_baselines3 import PPO

    from asi_design.policy.export import export_model, load_policy_state

    full = load_policy_state(trained)
    meta = json.loads((trained / "shooter.json").read_text())
    assert meta["sb3_policy"]["file"] == "shooter.policy.npz" and sorted(full) == meta["sb3_policy"]["tensors"]
    assert {"value_net.weight", "mlp_extractor.value_net.0.weight", "action_net.weight"} <= set(full)
    actor = load_model(trained).arrays()
    assert np.array_equal(full["action_net.weight"], actor["4.weight"])  # the actor file is the policy's actor
    assert meta["obs_count"] > 20_000
    done = export_model(trained, tmp_path, seed=9)
    assert done.critic == "trained"
    state = PPO.load(done.zip, device="cpu").policy.state_dict()
    for k, v in full.items():
        assert np.array_equal(state[k].numpy(), v), k
    # a policy file of another model is refused, naming it
    bad = dict(full, **{"action_net.bias": full["action_net.bias"] + 1})
    np.savez(trained / "shooter.policy.npz", **bad)
    try:
        with pytest.raises(ModelError, match="differs from the model's actor"):
            export_model(trained, tmp_path / "bad")
    finally:
        np.savez(trained / "shooter.policy.npz", **full)
