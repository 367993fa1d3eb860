"""The compiled actor takes the numpy reference's actions: over office incidents, and tier by tier.

:class:`asi_design.policy.actor.CompiledActor` decides most envs in float32, hands those whose
uniform falls near a cumulative probability to float64 and the closest of those to the numpy
reference (``ShooterModel.action_probs``). These tests run the shipped shooter both ways on the
same observations, check each tier's probabilities against the reference's on real inputs, force
every env down to the next tier, and check the compiled pieces (uniforms, tanh, sums) one by one.
"""

from __future__ import annotations

from types import SimpleNamespace

import numba
import numpy as np
import pytest

from asi_design.core.streams import episode_uniforms, stream_salt
from asi_design.io.registry import load_plan
from asi_design.policy.actor import MARGIN, SCREEN, CompiledActor, sample_actions
from asi_design.policy.model import ShooterModel, _dense, load_model
from asi_design.shooters.ppo import _STREAM, PPOShooter
from asi_design.sim import SimConfig, Simulator
from asi_design.world.build import build_world

STEPS, ENVS = 600, 64


@pytest.fixture(scope="module")
def office():
    """Two 30 s office incidents per env (episode ends and memory resets included), acted on both ways.

    The numpy shooter's actions step the simulator; the compiled shooter acts on the same
    observations and state beside it. Returns the mismatches, the compiled actor's tier counts
    and every network input with its episode key and step.
    """
    plan = load_plan("layouts/office.yaml")
    cfg = SimConfig.preset("default", occupants=plan.occupant_count, response_time=30.0)
    sim = Simulator(build_world(plan), config=cfg, n_envs=ENVS, seed=4)
    fast, ref = PPOShooter(), PPOShooter(compiled=False)
    model, inputs, keys, steps = ref.model, [], [], []

    class _Recorder:  # the reference's network, keeping what it reads
        obs_dim, meta = model.obs_dim, model.meta

        def action_probs(self, x):
            inputs.append(np.array(x, copy=True))
            return model.action_probs(x)

    ref.model = _Recorder()
    obs = sim.reset()
    mismatches = 0
    for _ in range(STEPS):
        state = sim.policy_state
        keys.append(np.array(state.episode_key))
        steps.append(np.array(state.episode_step))
        a, b = fast.act(obs, state), ref.act(obs, state)
        mismatches += int((a != b).sum())
        obs = sim.step(b)[0]
    return SimpleNamespace(
        mismatches=mismatches,
        decided=fast._actor.decided.copy(),
        model=model,
        x=np.concatenate(inputs),
        keys=np.concatenate(keys),
        steps=np.concatenate(steps),
    )


def test_the_compiled_shooter_takes_the_numpy_shooters_actions_in_office_incidents(office):
    assert office.mismatches == 0
    assert office.decided.sum() == STEPS * ENVS
    assert office.decided[1] > 0  # the float64 tier had envs to decide, and decided them the same
    assert (office.steps == 0).sum() >= 2 * ENVS  # every env began a second incident


def test_each_tier_is_well_within_its_margin_of_the_reference_on_real_observations(office):
    rng = np.random.default_rng(0)
    x = office.x
    wide = (rng.normal(size=(5000, x.shape[1])) * x.std(axis=0) * 3 + x.mean(axis=0)).astype(np.float32)
    x = np.concatenate([x, wide])
    actor = CompiledActor(office.model)
    ref = office.model.action_probs(x)
    assert np.abs(actor.probabilities(x) - ref).max() < SCREEN / 100
    assert np.abs(actor.probabilities(x, precision=64) - ref).max() < MARGIN / 10_000


def test_the_deterministic_policy_takes_the_references_argmax(office):
    x = office.x[:20_000]
    actor = CompiledActor(office.model)
    got = actor.act(x, office.keys[:20_000], office.steps[:20_000], stream_salt(_STREAM), deterministic=True)
    assert np.array_equal(got, office.model.action_probs(x).argmax(axis=1))


def _reference(model, x, keys, steps):
    u = episode_uniforms(SimpleNamespace(episode_key=keys, episode_step=steps), _STREAM)
    return sample_actions(model.action_probs(x), u)


@pytest.mark.parametrize("screen, margin, tier", [(1.0, MARGIN, 1), (1.0, 1.0, 2)])
def test_envs_handed_on_are_decided_by_the_next_tier_the_same(office, screen, margin, tier):
    x, keys, steps = office.x[:3000], office.keys[:3000], office.steps[:3000]
    actor = CompiledActor(office.model, screen=screen, margin=margin)
    got = actor.act(x, keys, steps, stream_salt(_STREAM))
    assert np.array_equal(got, _reference(office.model, x, keys, steps))
    assert actor.decided[0] == 0 and actor.decided[tier] >= (2900 if tier == 1 else 3000)


def test_an_observation_with_a_nan_is_left_to_the_reference(office):
    x, keys, steps = office.x[:40].copy(), office.keys[:40], office.steps[:40]
    x[7, 3] = np.nan
    actor = CompiledActor(office.model)
    assert np.array_equal(actor.act(x, keys, steps, stream_salt(_STREAM)), _reference(office.model, x, keys, steps))
    assert actor.decided[2] == 1


@pytest.mark.parametrize("hidden", [(16,), (8,), (24, 32), (32, 16, 16)])
@pytest.mark.parametrize("n_envs", [1, 3, 9, 13])
def test_models_of_any_shape_and_batches_of_any_width_act_as_the_reference(hidden, n_envs):
    """Widths that take the tiles (multiples of 16), dot products (inputs of 8s) and plain loops; ragged blocks."""
    rng = np.random.default_rng(len(hidden) * 100 + n_envs)
    sizes = [11, *hidden, 5]
    layers = tuple(
        (rng.normal(size=(o, i)).astype(np.float32), rng.normal(size=o).astype(np.float32))
        for i, o in zip(sizes, sizes[1:])
    )
    model = ShooterModel(
        layers=layers,
        obs_mean=rng.normal(size=11).astype(np.float32),
        obs_var=rng.uniform(0.5, 2, 11).astype(np.float32),
        clip_obs=10.0,
        epsilon=1e-8,
        meta={},
    )
    actor = CompiledActor(model)
    for _ in range(20):
        x = rng.normal(size=(n_envs, 11)).astype(np.float32)
        keys = rng.integers(0, 2**63, n_envs).astype(np.uint64)
        steps = rng.integers(0, 3000, n_envs)
        assert np.array_equal(actor.act(x, keys, steps, stream_salt(_STREAM)), _reference(model, x, keys, steps))
        assert np.abs(actor.probabilities(x) - model.action_probs(x)).max() < SCREEN / 100


def test_the_compiled_uniforms_are_episode_uniforms_bit_for_bit():
    from asi_design.policy.actor import episode_uniform

    @numba.njit
    def uniforms(keys, steps, salt):
        return np.array([episode_uniform(keys[i], steps[i], salt) for i in range(keys.shape[0])])

    rng = np.random.default_rng(2)
    keys = rng.integers(0, 2**64 - 1, 10_000, dtype=np.uint64)
    steps = rng.integers(0, 100_000, 10_000)
    for stream in (_STREAM, 1, 2**40 + 3):
        want = episode_uniforms(SimpleNamespace(episode_key=keys, episode_step=steps), stream)
        assert np.array_equal(uniforms(keys, steps, stream_salt(stream)), want)


def test_tanh_is_within_a_few_units_in_the_last_place_in_both_precisions():
    from asi_design.policy.actor import _tanh

    @numba.njit(error_model="numpy")
    def tanh(x):
        out = np.empty_like(x)
        for i in range(x.shape[0]):
            out[i] = _tanh(x[i])
        return out

    rng = np.random.default_rng(3)
    x = np.concatenate([rng.normal(0, s, 200_000) for s in (1e-3, 0.1, 1, 3, 30)] + [np.linspace(-25, 25, 100_001)])
    want = np.tanh(x)
    assert (np.abs(tanh(x) - want) <= 5 * np.spacing(np.abs(want))).all()
    x32 = x.astype(np.float32)
    want = np.tanh(x32.astype(np.float64))
    assert tanh(x32).dtype == np.float32
    assert (np.abs(tanh(x32) - want) <= 5 * np.spacing(np.abs(want).astype(np.float32))).all()
    assert tanh(np.array([0.0, -0.0])).tolist() == [0.0, -0.0] and np.signbit(tanh(np.array([-0.0])))[0]


def test_the_float64_sums_are_the_references_bit_for_bit():
    from asi_design.policy.actor import _loops

    rng = np.random.default_rng(4)
    for d_in, d_out in ((68, 128), (128, 128), (128, 5), (7, 3)):
        src = rng.normal(size=(8, d_in))
        w = rng.normal(size=(d_in, d_out))
        b = rng.normal(size=d_out)
        dst = np.empty((8, d_out))
        _loops(src, 8, w, b, dst)
        assert np.array_equal(dst, _dense(src, w, b))


def test_the_shipped_model_runs_compiled_and_a_stand_in_model_in_numpy():
    shooter = PPOShooter()
    assert shooter._compiled_actor() is not None
    assert PPOShooter(compiled=False)._compiled_actor() is None
    model = load_model()

    class _StandIn:
        obs_dim, meta = model.obs_dim, model.meta

        def action_probs(self, x):
            return model.action_probs(x)

    shooter.model = _StandIn()
    assert shooter._compiled_actor() is None
