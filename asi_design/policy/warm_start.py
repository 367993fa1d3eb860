"""``train --init-from MODEL``: start a training run from a trained model, with memory added.

A memory (:mod:`asi_design.policy.memory`) trained from scratch must learn to find people *and*
what its memory means at once; at 10 M and 40 M steps that cost more than the memory gave
(docs/shooter.md). Starting from a trained memoryless model separates the two: its actor and
critic go into the new network unchanged, and the weights that read the new memory values
start at zero, so the new policy at step 0 acts exactly as the model it starts from (the same
action probabilities, to float rounding) and training only has to learn what the memory adds.

What carries over:

- every tensor of the model's full SB3 policy (``shooter.policy.npz``: actor and critic). The
  first layers of both networks gain zero columns for the inputs the model did not have;
- the observation normaliser: the model's mean, variance and count for its own inputs. The new
  memory values get the mean and variance they have when the model plays: it plays
  ``warmup`` steps in every environment first (one whole incident, 3,000 steps, by default),
  its actions sampled from its own probabilities, and the memory values seen are measured.
  Without that, the memory would enter the network unscaled (values of 0.01-0.2 beside
  normalised sensor values near 1) under the model's count of 40 M observations, which the
  running statistics never outgrow: the first try left the memory weights at a hundredth of
  the sensor's after 10 M steps (docs/shooter.md).

The model's inputs must be a prefix of the new ones: one frame (no frame stack), and either no
memory, the same memory as the run's, or the run's less its stair values (which come last). A
model without a full policy (no trained critic) is refused: advantages from a fresh critic would
push the copied actor anywhere.

``tune="new-inputs"`` (:func:`freeze_base`) trains only the actor's weights that read the new
inputs (and the whole critic, which never acts): every other actor weight and the normaliser
stay the model's, bit for bit, and the new inputs are scaled about 0 (mean 0, their mean square
as the variance). Where the new inputs are 0, as the stair values are on a one-storey plan, the
new model's actions are then exactly the old one's: it learns the stairs without relearning, or
forgetting, a floor.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from asi_design.core.errors import ModelError
from asi_design.policy.adapted import weights_sha256
from asi_design.policy.export import load_policy_state
from asi_design.policy.model import input_layout, load_model, model_paths, policy_state_path

__all__ = ["FIRST_LAYERS", "check_frozen", "freeze_base", "warm_start", "without_stairs"]

FIRST_LAYERS = ("mlp_extractor.policy_net.0.weight", "mlp_extractor.value_net.0.weight")


def warm_start(
    algo, venv, base: str | Path | None, *, memory, warmup: int | None = None, seed: int = 0, centred: bool = False
) -> dict[str, Any]:
    """Load the model at ``base`` (None: the shipped one) into ``algo`` (an SB3 PPO) and ``venv`` (its VecNormalize).

    Args:
        memory: the run's :class:`~asi_design.policy.memory.MemoryMap` (or None).
        warmup: steps per environment the model plays to measure its new inputs' statistics
            (None: one whole incident of the run's rules; 0: none, mean 0 and variance 1).
        seed: the warm-up's action draws (training keeps them at 0, whatever its own seed: the
            shipped model was made so).
        centred: scale the new inputs about 0 (mean 0, variance their mean square, at least
            :data:`CENTRED_MIN_VAR`), so that a new input of 0 stays 0 after the normaliser
            (``tune="new-inputs"``).

    Returns:
        What the model's metadata records of the start: the base's path, command, steps and the
        SHA-256 of its weights (:func:`~asi_design.policy.adapted.weights_sha256`: of the arrays,
        so the same weights give the same hash whenever their file was written); for a base
        written by ``asi-design imitate``, its ``imitation`` record too (teacher, the model it
        taught and that model's hash, the rounds).

    Raises:
        ModelError: the base is missing or damaged, kept no full policy, or its inputs are not a
            prefix of the run's.
    """
    model = load_model(base)
    name = str(base) if base is not None else "shipped model"
    layout = input_layout(model)
    if layout.frames != 1:
        raise ModelError(f"{name}: --init-from takes a model of one frame (this one stacks {layout.frames})")
    _check_aims(name, layout.memory, memory)
    if layout.memory is not None and layout.memory not in _prefixes(memory):
        raise ModelError(
            f"{name}: its memory ({layout.memory.to_dict()}) differs from this run's; --init-from adds a "
            "memory to a model without one, adds the stair values or the room values, aims the room values "
            "along the walk's openings or the sighting along the walk, or keeps the same memory"
        )
    full = load_policy_state(base)
    if full is None:
        raise ModelError(f"{name}: the model kept no full policy (shooter.policy.npz), so no critic to start from")
    state = algo.policy.state_dict()
    missing = sorted(set(state) - set(full))
    if missing:
        raise ModelError(f"{name}: not a PPO policy of this run's shape (missing {', '.join(missing[:3])})")
    new_dim = int(venv.observation_space.shape[0])
    old_dim = int(model.obs_dim)
    if old_dim > new_dim:
        raise ModelError(f"{name}: expects {old_dim} inputs, this run gives {new_dim}")
    loaded = {}
    for key, target in state.items():
        value = torch.as_tensor(np.asarray(full[key])).to(target.dtype)
        if key in FIRST_LAYERS:
            grown = torch.zeros_like(target)
            if value.shape != (target.shape[0], old_dim):
                raise ModelError(
                    f"{name}: its {key} has shape {tuple(value.shape)}, expected {(target.shape[0], old_dim)}"
                )
            grown[:, :old_dim] = value
            value = grown
        elif value.shape != target.shape:
            raise ModelError(
                f"{name}: its {key} has shape {tuple(value.shape)}, this run's network {tuple(target.shape)}"
            )
        loaded[key] = value
    algo.policy.load_state_dict(loaded)
    rms = venv.obs_rms
    mean, var = np.zeros(new_dim), np.ones(new_dim)
    mean[:old_dim] = np.asarray(model.meta["obs_mean"], np.float64)
    var[:old_dim] = np.asarray(model.meta["obs_var"], np.float64)
    if new_dim > old_dim:
        inner = venv.venv  # the raw observations, memory included, below the normaliser
        steps = int(inner.unwrapped.sim.config.cap_steps if warmup is None else warmup)
        if steps > 0:
            mean[old_dim:], var[old_dim:] = _measure(model, inner, steps, old_dim, seed, centred)
    rms.mean, rms.var = mean, var
    rms.count = float(model.meta.get("obs_count") or 1e6)
    record = {
        "model": name,
        "command": model.meta.get("command"),
        "steps": model.meta.get("steps"),
        "obs_dim": old_dim,
        "weights_sha256": weights_sha256(base),
        "warmup_steps_per_env": int(steps) if new_dim > old_dim else 0,
        "new_inputs_mean": [round(float(x), 6) for x in mean[old_dim:]],
        "new_inputs_var": [round(float(x), 6) for x in var[old_dim:]],
    }
    taught = model.meta.get("imitation")
    if taught:  # a model from `asi-design imitate`: where its actor was taught from, so the lineage reads on
        record["imitation"] = {k: taught[k] for k in ("teacher", "base", "config", "rounds") if k in taught}
    return record


_AIMS = (
    ("room_portals", "--room-portals", "aims its room values along the walk's openings"),
    ("sight_walk", "--sight-walk", "aims its sighting along the walk round furniture"),
    ("ray_walk", "--ray-walk", "reads its rays as the walk sees them"),
    ("furniture_rays", "--furniture-rays", "reads every ray at the furniture in its way"),
)


def _check_aims(name: str, base, memory) -> None:
    """A one-line error where the run's memory is the base's less some of its aims (the same values,
    which would then say something else): what to add to go on training it."""
    if base is None or memory is None:
        return
    lost = [(flag, what) for field, flag, what in _AIMS if getattr(base, field) and not getattr(memory, field)]
    plain = {field: False for field, _, _ in _AIMS}
    if lost and dataclasses.replace(base, **plain) == dataclasses.replace(memory, **plain):
        phrases = [what for _, what in lost]
        for i in range(len(phrases) - 1, 0, -1):  # "aims A and aims B" reads "aims A and B"
            verb = phrases[i].split(" ", 1)[0]
            if phrases[i - 1].split(" ", 1)[0] == verb:
                phrases[i] = phrases[i].split(" ", 1)[1]
        flags = " and ".join(flag for flag, _ in lost)
        them = "them" if len(lost) > 1 else "it"
        raise ModelError(
            f"{name}: it {' and '.join(phrases)}; add {flags} to go on training it "
            f"(without {them} the same inputs would say something else)"
        )


def _prefixes(memory) -> tuple:
    """The memories whose values are a prefix of ``memory``'s: itself, less its rooms (which come last),
    and less its stairs where it has no rooms (the stairs come last then); with room portals, the
    same memory without them too (the same values, the room directions aimed at the next node), and
    with the sight walk, without it (the sighting's direction a straight line) and without both."""
    if memory is None:
        return (None,)
    out = [memory, memory.without_rooms()]
    if not memory.rooms:
        out.append(memory.without_stairs())
    if memory.room_portals:
        out.append(memory.without_portals())
    if memory.sight_walk:
        out += [m.without_sight_walk() for m in list(out) if m is not None]
    if memory.ray_walk:
        out += [m.without_ray_walk() for m in list(out) if m is not None]
    if memory.furniture_rays:
        out += [m.without_furniture_rays() for m in list(out) if m is not None]
    return tuple(out)


def _measure(model, venv, steps: int, old_dim: int, seed: int, centred: bool) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance of the inputs past ``old_dim`` over ``steps`` steps of ``model`` playing in ``venv``.

    ``centred``: mean 0 and the mean square as the variance.
    """
    rng = np.random.default_rng(seed)
    obs = venv.reset()
    total = np.zeros(obs.shape[1] - old_dim)
    squares = np.zeros_like(total)
    n = 0
    for _ in range(steps):
        probs = model.action_probs(obs[:, :old_dim])
        cum = np.cumsum(probs, axis=1)
        actions = np.minimum((cum < rng.random((len(obs), 1)) * cum[:, -1:]).sum(axis=1), probs.shape[1] - 1)
        venv.step_async(actions)
        obs = venv.step_wait()[0]
        extra = obs[:, old_dim:].astype(np.float64)
        total += extra.sum(axis=0)
        squares += (extra * extra).sum(axis=0)
        n += len(extra)
    mean = total / n
    if centred:  # an input the model seldom meets (the way down, when it never climbs) still gets a fair scale
        return np.zeros_like(mean), np.maximum(squares / n, CENTRED_MIN_VAR)
    return mean, np.maximum(squares / n - mean * mean, 1e-4)


_ACTOR = ("mlp_extractor.policy_net.", "action_net.")

CENTRED_MIN_VAR = 0.25
"""The least variance a centred new input gets: a value of +-1 becomes +-2 after the normaliser."""


def freeze_base(algo, venv, old_dim: int) -> None:
    """Train only what reads the inputs past ``old_dim``: see the module docstring (``tune="new-inputs"``).

    The actor's other weights stop taking gradients (Adam skips them), the first layer's columns
    for the old inputs get a zero gradient (so Adam's moments, and its steps, stay exactly 0), and
    the normaliser stops updating.
    """
    new_dim = int(venv.observation_space.shape[0])
    if new_dim <= old_dim:
        raise ModelError(
            f"--tune new-inputs: the model started from reads all {old_dim} inputs of this run already, so no "
            "weights are new (start from a model without the memory or stair values this run adds)"
        )
    first = FIRST_LAYERS[0]
    for key, param in algo.policy.named_parameters():
        if key == first:
            param.register_hook(lambda g: torch.cat([torch.zeros_like(g[:, :old_dim]), g[:, old_dim:]], dim=1))
        elif key.startswith(_ACTOR):
            param.requires_grad_(False)
    venv.training = False


def without_stairs(model: str | Path | None, dst: str | Path) -> Path:
    """``model`` (one with stair values) less its stair inputs, written to ``dst``: the model its third stage began from.

    The stair values are the input's last columns and only their weights were trained
    (:func:`freeze_base`), so cutting them off gives the second-stage model back bit for bit:
    its weights' SHA-256 is the ``init_from.weights_sha256`` the training recorded. This is
    how the third stage is rerun from the shipped model (``examples/train_shooter.py --stage2
    shipped``), and how the tests check the claim.

    Raises:
        ModelError: the model has no stair values, or room values after them.
    """
    loaded = load_model(model)
    layout = input_layout(loaded)
    if layout.memory is None or not layout.memory.stairs:
        raise ModelError(f"{model or 'the shipped model'}: has no stair values to take off")
    if layout.memory.rooms:
        raise ModelError(f"{model or 'the shipped model'}: its stair values are not its last inputs (the rooms are)")
    old = loaded.obs_dim - layout.memory.stair_dim
    npz, _, meta_path = model_paths(model)
    dst = Path(dst)
    dst.mkdir(parents=True, exist_ok=True)
    with np.load(npz, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["0.weight"] = arrays["0.weight"][:, :old]
    arrays["obs_mean"], arrays["obs_var"] = arrays["obs_mean"][:old], arrays["obs_var"][:old]
    np.savez(dst / "shooter.npz", **arrays)
    with np.load(policy_state_path(model), allow_pickle=False) as data:
        full = {k: data[k][:, :old] if k in FIRST_LAYERS else data[k] for k in data.files}
    np.savez(dst / "shooter.policy.npz", **full)
    meta = json.loads(meta_path.read_text())
    meta.update(obs_dim=old, memory_map=layout.memory.without_stairs().to_dict())
    meta["obs_mean"], meta["obs_var"] = meta["obs_mean"][:old], meta["obs_var"][:old]
    (dst / "shooter.json").write_text(json.dumps(meta, indent=2, sort_keys=True))
    return dst


def check_frozen(algo, base: str | Path | None, old_dim: int) -> None:
    """Raise unless every actor weight but the new inputs' is still ``base``'s, bit for bit.

    Raises:
        ModelError: a weight moved (the training run would not keep the model's one-storey play).
    """
    full = load_policy_state(base)
    for key, value in algo.policy.state_dict().items():
        if not key.startswith(_ACTOR):
            continue
        now = value.detach().cpu().numpy()
        then = np.asarray(full[key])
        if key == FIRST_LAYERS[0]:
            now = now[:, :old_dim]
        if not np.array_equal(now, then.astype(now.dtype)):
            raise ModelError(f"--tune new-inputs: the actor's {key} moved; the base model's play is not kept")
