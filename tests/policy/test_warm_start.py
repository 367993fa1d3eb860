"""``train --init-from``: a trained model carried into a network with memory, playing as before at step 0."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from asi_design.core.errors import ConfigError, ModelError
from asi_design.policy.config import TrainConfig
from asi_design.policy.export import load_policy_state
from asi_design.policy.model import load_model
from asi_design.policy.train import _make, train, training_worlds
from asi_design.policy.warm_start import FIRST_LAYERS, warm_start, without_stairs


@pytest.fixture(scope="module")
def worlds():
    return training_worlds(2, seed=0, curriculum="mixed")


@pytest.fixture(scope="module")
def memoryless(tmp_path_factory, worlds):
    """A small model without memory, the kind the shipped model's second stage started from."""
    return _trained(tmp_path_factory.mktemp("base"), worlds)


def _small(**options) -> TrainConfig:
    return TrainConfig.fine_tune(
        steps=2048,
        n_envs=16,
        n_steps=64,
        batch_size=512,
        layouts=2,
        summary_every=1024,
        checkpoint_every=1024,
        seed=4,
        init_warmup=50,
        **options,
    )


def _probs_and_values(algo, obs):
    with torch.no_grad():
        t = torch.as_tensor(obs).float()
        return (
            algo.policy.get_distribution(t).distribution.probs.numpy(),
            algo.policy.predict_values(t).numpy().ravel(),
        )


@pytest.mark.parametrize(
    "memory", [{"memory_map": True}, {"memory_sight": True}, {"memory_map": True, "memory_sight": True}, {}]
)
def test_the_started_network_plays_and_values_as_the_model_it_starts_from(worlds, memoryless, memory):
    cfg = _small(init_from=str(memoryless), **memory)
    algo, venv, _ = _make(cfg, worlds)
    info = warm_start(algo, venv, memoryless, memory=cfg.memory(), warmup=60)
    base = load_model(memoryless)
    assert info["steps"] == base.meta["steps"] == 1024 and info["obs_dim"] == base.obs_dim == 38
    extra = cfg.memory().dim if cfg.memory() else 0
    assert venv.observation_space.shape == (38 + extra,)
    venv.training = False  # keep the statistics as loaded while the test walks
    rng = np.random.default_rng(2)
    venv.reset()
    raws = []
    for _ in range(40):
        venv.step(rng.integers(0, 5, 16))
        raws.append(venv.get_original_obs())
    raw = np.concatenate(raws)
    if extra:
        assert np.abs(raw[:, 38:]).max() > 0  # the memory says something the base model never heard
    probs, values = _probs_and_values(algo, venv.normalize_obs(raw))
    assert np.abs(probs - base.action_probs(raw[:, :38])).max() < 1e-5
    # the critic too: the base's own value head on its own inputs
    full = load_policy_state(memoryless)
    h = np.clip((raw[:, :38] - base.obs_mean) / np.sqrt(base.obs_var + base.epsilon), -10, 10)
    for k in (0, 2):
        h = np.tanh(h @ full[f"mlp_extractor.value_net.{k}.weight"].T + full[f"mlp_extractor.value_net.{k}.bias"])
    v = (h @ full["value_net.weight"].T + full["value_net.bias"]).ravel()
    assert np.abs(values - v).max() < 1e-3 * max(1.0, np.abs(v).max())
    state = algo.policy.state_dict()
    for key in FIRST_LAYERS:
        assert torch.count_nonzero(state[key][:, 38:]) == 0
    # the new inputs' statistics are those of the model's own play, the old ones the model's
    assert np.allclose(venv.obs_rms.mean[:38], base.meta["obs_mean"]) and venv.obs_rms.count == base.meta["obs_count"]
    assert info["warmup_steps_per_env"] == (60 if extra else 0) and len(info["new_inputs_mean"]) == extra
    if cfg.memory_map:
        assert info["new_inputs_mean"][12] == 1.0  # the visit map's centre: where it stands, always just visited
        assert 0 < np.mean(info["new_inputs_mean"][:25]) < 0.5 and max(info["new_inputs_var"][:25]) < 0.3
    if extra:
        assert np.allclose(venv.obs_rms.mean[38:], info["new_inputs_mean"], atol=1e-6)
        assert np.all(venv.obs_rms.var[38:] >= 1e-4)


def test_without_a_warm_up_the_new_inputs_start_unscaled(worlds, memoryless):
    cfg = _small(init_from=str(memoryless), memory_sight=True)
    algo, venv, _ = _make(cfg, worlds)
    warm_start(algo, venv, memoryless, memory=cfg.memory(), warmup=0)
    assert np.array_equal(venv.obs_rms.mean[38:], np.zeros(5)) and np.array_equal(venv.obs_rms.var[38:], np.ones(5))


def test_a_started_run_learns_to_read_its_memory_and_records_where_it_began(worlds, memoryless, tmp_path):
    cfg = _small(init_from=str(memoryless), memory_map=True, memory_sight=True)
    path = train(cfg, tmp_path, worlds=worlds, progress=False, command="pytest")
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["init_from"]["model"] == str(memoryless) and meta["init_from"]["steps"] == 1024
    assert len(meta["init_from"]["weights_sha256"]) == 64
    assert meta["train_config"]["init_from"] == str(memoryless) and meta["train_config"]["ent_coef"] == 0.001
    assert meta["obs_dim"] == 38 + 30 and meta["memory_map"]["visits"] and meta["memory_map"]["sight"]
    assert meta["init_from"]["warmup_steps_per_env"] == 50 and len(meta["init_from"]["new_inputs_mean"]) == 30
    trained = load_model(tmp_path)
    w = trained.arrays()["0.weight"]  # the actor's first layer, (128, 68)
    assert w.shape == (128, 68) and np.abs(w[:, 38:]).max() > 0  # the zero columns moved: it reads the memory
    base = load_model(memoryless).arrays()["0.weight"]
    assert np.abs(w[:, :38] - base).max() < 0.05  # 2,048 steps move the sensor's weights a little, not away


def test_fine_tune_defaults_and_explicit_options():
    cfg = TrainConfig.fine_tune(init_from="shipped")
    assert (cfg.learning_rate, cfg.clip_range, cfg.clip_range_final, cfg.ent_coef) == (3e-4, 0.1, 0.1, 0.001)
    assert TrainConfig.fine_tune(learning_rate=5e-5).learning_rate == 5e-5
    assert TrainConfig().learning_rate == 3e-4 and TrainConfig().init_from is None


def _trained(out, worlds, **options):
    cfg = TrainConfig(
        steps=1024,
        n_envs=16,
        n_steps=64,
        batch_size=512,
        layouts=2,
        summary_every=1024,
        checkpoint_every=1024,
        seed=5,
        **options,
    )
    train(cfg, out, worlds=worlds, progress=False, command="pytest")
    return out


def test_models_that_cannot_start_a_run_are_refused(worlds, memoryless, tmp_path):
    cfg = _small(init_from="x", memory_map=True)
    algo, venv, _ = _make(cfg, worlds)
    folder = tmp_path / "m"
    shutil.copytree(memoryless, folder, ignore=shutil.ignore_patterns("checkpoints"))
    (folder / "shooter.policy.npz").unlink()
    with pytest.raises(ModelError, match="kept no full policy"):
        warm_start(algo, venv, folder, memory=cfg.memory())
    with pytest.raises(ModelError, match="stacks 2"):
        warm_start(algo, venv, _trained(tmp_path / "stack", worlds, frame_stack=2), memory=cfg.memory())
    with pytest.raises(ModelError, match="differs from this run's"):
        warm_start(algo, venv, _trained(tmp_path / "sight", worlds, memory_sight=True), memory=cfg.memory())
    with pytest.raises(ModelError, match="differs from this run's"):  # the shipped model remembers visits, sightings...
        warm_start(algo, venv, None, memory=cfg.memory())
    with pytest.raises(ModelError, match="not found"):
        warm_start(algo, venv, tmp_path / "nowhere", memory=cfg.memory())


def test_the_command_line_goes_on_training_the_shipped_model_with_its_memory(tmp_path):
    from asi_design.cli import main

    code = main(
        [
            "train",
            "--init-from",
            "shipped",
            "--memory-map",
            "--memory-sight",
            "--memory-stairs",
            "--memory-rooms",
            "--room-portals",
            "--sight-walk",
            "--ray-walk",
            "--furniture-rays",
            "--steps",
            "2048",
            "--n-envs",
            "16",
            "--layouts",
            "2",
            "--out",
            str(tmp_path),
            "--quiet",
        ]
    )
    assert code == 0
    meta = json.loads((tmp_path / "shooter.json").read_text())
    shipped = load_model()
    assert meta["init_from"]["model"] == "shipped model" and meta["init_from"]["steps"] == shipped.meta["steps"]
    assert meta["obs_dim"] == shipped.obs_dim == 38 + 30 + 9 + 9 and meta["init_from"]["warmup_steps_per_env"] == 0
    assert meta["train_config"]["ent_coef"] == 0.001
    w, w0 = load_model(tmp_path).arrays()["0.weight"], shipped.arrays()["0.weight"]
    # it went on from the shipped weights (two rollouts: the second's update has a learning rate of 0)
    assert w.shape == w0.shape and 0 < np.abs(w - w0).max() < 0.05


def test_a_missing_model_to_start_from_is_one_line_before_any_layout_is_built(run_cli, tmp_path):
    res = run_cli("train", "--init-from", tmp_path / "no-model", "--steps", "1024", "--out", tmp_path / "out")
    assert res.code != 0 and len(res.err_lines) == 1 and "no-model" in res.err and "not found" in res.err
    assert not (tmp_path / "out").exists()


def test_a_resumed_started_run_takes_its_weights_and_its_record_from_the_checkpoint(worlds, memoryless, tmp_path):
    cfg = _small(init_from=str(memoryless), memory_map=True)
    train(cfg, tmp_path, worlds=worlds, progress=False)
    first = json.loads((tmp_path / "shooter.json").read_text())["init_from"]
    longer = TrainConfig.fine_tune(
        **{**cfg.to_dict(), "hidden": tuple(cfg.hidden), "occupants_range": tuple(cfg.occupants_range), "steps": 3072}
    )
    train(longer, tmp_path, worlds=worlds, progress=False, resume=True)
    meta = json.loads((tmp_path / "shooter.json").read_text())
    assert meta["steps"] == 3072 and meta["init_from"] == first


@pytest.fixture(scope="module")
def two_buildings():
    return training_worlds(2, seed=0, curriculum="buildings")


#: The third stage, shipped before the room values (examples/train_shooter.py): the fourth began from it.
STAGE3 = Path(__file__).resolve().parents[1] / "data" / "shooter_stage3"
#: The fourth stage, shipped before the imitation: the fifth (the insider's moves taught) began from it.
STAGE4 = Path(__file__).resolve().parents[1] / "data" / "shooter_rooms"


def _without_stairs(model, dst) -> str:
    return str(without_stairs(model, dst))


def test_the_fourth_stage_kept_in_the_repository_went_on_from_the_third():
    from asi_design.policy.adapted import weights_sha256

    meta = load_model(STAGE4).meta
    assert (
        meta["memory_map"]["rooms"] and meta["memory_map"]["stairs"] and "tune" not in meta["train_config"]
    )  # every weight
    assert (
        meta["init_from"]["obs_dim"] == 38 + 30 + 9 and meta["init_from"]["steps"] == load_model(STAGE3).meta["steps"]
    )
    assert meta["init_from"]["weights_sha256"] == weights_sha256(STAGE3)


def _example():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "train_shooter", Path(__file__).parents[2] / "examples" / "train_shooter.py"
    )
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


def test_the_ninth_stage_kept_in_the_repository_is_the_last_of_the_taught_stages():
    from asi_design.policy.adapted import weights_sha256

    example = _example()
    meta = load_model(example.STAGE9_KEPT).meta
    last, before = example.LATER[-1], example.LATER[-2]
    cfg = example.stage_config(last, meta["train_config"]["init_from"])
    assert meta["train_config"] == cfg.to_dict()  # the example's ninth stage, every setting
    assert meta["memory_map"]["rooms"] and meta["memory_map"]["stairs"] and meta["seed"] == 2
    assert "room_portals" not in meta["memory_map"]  # aimed at the next node's point
    start = meta["init_from"]  # the eighth: one-storey plans and buildings in one run
    assert f"--curriculum {before.curriculum} --layouts {before.layouts} --steps {before.steps} " in start["command"]
    assert start["obs_dim"] == meta["obs_dim"] == 38 + 30 + 9 + 9 and start["weights_sha256"] != weights_sha256(STAGE4)


def test_the_shipped_model_is_the_last_stage_of_the_example_that_rebuilds_it():
    from asi_design.policy.adapted import weights_sha256

    example = _example()
    meta = load_model().meta
    last = example.AIMED[-1]
    cfg = example.stage_config(last, meta["train_config"]["init_from"])
    assert meta["train_config"] == cfg.to_dict()  # the example's last stage, every setting
    memory = meta["memory_map"]
    assert memory["furniture_rays"] and memory["ray_walk"] and memory["sight_walk"] and memory["room_portals"]
    for option in (
        "--room-portals",
        "--sight-walk",
        "--ray-walk",
        "--furniture-rays",
        f"--curriculum {last.curriculum}",
        f"--layouts {last.layouts}",
        f"--steps {last.steps}",
        f"--seed {last.seed}",
    ):
        assert option + " " in meta["command"], option
    # it began from the twelfth stage, kept in the repository: the same weights, bit for bit
    assert len(example.AIMED) == 4
    assert meta["init_from"]["weights_sha256"] == weights_sha256(example.STAGE12_KEPT)
    assert meta["init_from"]["steps"] == load_model(example.STAGE12_KEPT).meta["steps"]
    assert meta["obs_dim"] == 38 + 30 + 9 + 9


@pytest.mark.parametrize(
    ("kept", "stage", "before", "has", "lacks"),
    [
        ("STAGE12_KEPT", 2, "STAGE11_KEPT", "ray_walk", "furniture_rays"),  # the twelfth, from the kept eleventh
        ("STAGE11_KEPT", 1, "STAGE10_KEPT", "sight_walk", "ray_walk"),  # the eleventh, from the kept tenth
        ("STAGE10_KEPT", 0, "STAGE9_KEPT", "room_portals", "sight_walk"),  # the tenth, from the kept ninth
    ],
)
def test_each_stage_kept_in_the_repository_began_from_the_one_kept_before_it(kept, stage, before, has, lacks):
    from asi_design.policy.adapted import weights_sha256

    example = _example()
    meta = load_model(getattr(example, kept)).meta
    cfg = example.stage_config(example.AIMED[stage], meta["train_config"]["init_from"])
    assert meta["train_config"] == cfg.to_dict()  # the example's stage, every setting
    assert meta["memory_map"][has] and lacks not in meta["memory_map"]
    assert meta["init_from"]["weights_sha256"] == weights_sha256(getattr(example, before))
    assert meta["init_from"]["steps"] == load_model(getattr(example, before)).meta["steps"]


def test_the_third_stage_less_its_stair_inputs_is_the_model_its_stairs_were_trained_on(tmp_path):
    from asi_design.policy.adapted import weights_sha256

    meta = load_model(STAGE3).meta
    start = meta["init_from"]
    assert meta["memory_map"]["stairs"] and meta["train_config"]["tune"] == "new-inputs"
    assert meta["train_config"]["curriculum"] == "buildings" and start["obs_dim"] == 38 + 30
    # which was the model with memory, 10 M steps on from the memoryless C-40M (docs/shooter.md)
    assert start["steps"] == 10_014_720 and "--memory-map --memory-sight" in start["command"]
    # bit for bit: the weights' hash of the stripped copy is the one the training recorded of its start
    assert weights_sha256(_without_stairs(STAGE3, tmp_path / "base")) == start["weights_sha256"]


def test_tuning_only_the_stair_inputs_keeps_the_base_models_one_storey_play_bit_for_bit(
    two_buildings, small_plan, tmp_path
):
    from asi_design.shooters.ppo import PPOShooter
    from asi_design.sim import run_episodes
    from asi_design.world.build import build_world

    base = _without_stairs(STAGE3, tmp_path / "base")
    before = load_model(base)
    cfg = _small(
        init_from=base,
        memory_map=True,
        memory_sight=True,
        memory_stairs=True,
        tune="new-inputs",
        curriculum="buildings",
        learning_rate=3e-3,
    )
    train(cfg, tmp_path / "tuned", worlds=two_buildings, progress=False)
    tuned = load_model(tmp_path / "tuned")
    old = before.obs_dim
    assert tuned.obs_dim == old + 9
    w, w0 = tuned.arrays()["0.weight"], before.arrays()["0.weight"]
    # the old inputs' weights, every other layer and the normaliser are the base model's, exactly;
    # the stair inputs' weights moved from 0 and their mean is 0 (so 0 stays 0 after the normaliser)
    assert np.array_equal(w[:, :old], w0) and np.abs(w[:, old:]).max() > 0
    for key, value in before.arrays().items():
        if key not in ("0.weight", "obs_mean", "obs_var"):  # the normaliser: old part just below
            assert np.array_equal(tuned.arrays()[key], value), key
    assert np.array_equal(tuned.obs_mean[:old], before.obs_mean) and (tuned.obs_mean[old:] == 0).all()
    assert np.array_equal(tuned.obs_var[:old], before.obs_var)
    assert (tuned.obs_var[old:] >= 0.25).all()
    assert tuned.meta["init_from"]["obs_dim"] == old and tuned.meta["train_config"]["tune"] == "new-inputs"
    # so on a plan of one storey the runs are the base model's, record for record
    world = build_world(small_plan)
    a = run_episodes(world, PPOShooter(tuned), n_runs=6, seed=3)
    b = run_episodes(world, PPOShooter(before), n_runs=6, seed=3)
    assert [r.to_dict() for r in a] == [r.to_dict() for r in b]


def test_tuning_only_new_inputs_needs_a_model_to_start_from():
    with pytest.raises(ConfigError, match="needs --init-from"):
        TrainConfig(tune="new-inputs")


def test_the_stair_values_cannot_be_tuned_on_a_model_that_reads_them_already(two_buildings, tmp_path):
    cfg = _small(
        init_from=str(STAGE3),
        memory_map=True,
        memory_sight=True,
        memory_stairs=True,
        tune="new-inputs",
        curriculum="buildings",
    )
    with pytest.raises(ModelError, match="reads all 77 inputs of this run already"):
        train(cfg, tmp_path / "again", worlds=two_buildings, progress=False)
    with pytest.raises(ModelError, match="has no stair values"):
        without_stairs(_without_stairs(STAGE3, tmp_path / "base"), tmp_path / "twice")
    with pytest.raises(ModelError, match="not its last inputs"):
        without_stairs(None, tmp_path / "shipped")  # the shipped model's rooms come after its stairs
