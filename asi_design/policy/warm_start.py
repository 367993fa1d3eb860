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
memory or the same memory as the run's. A model without a full policy (no trained critic) is
refused: advantages from a fresh critic would push the copied actor anywhere.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch

from asi_design.core.errors import ModelError
from asi_design.policy.adapted import weights_sha256
from asi_design.policy.export import load_policy_state
from asi_design.policy.model import input_layout, load_model

__all__ = ["FIRST_LAYERS", "warm_start"]

FIRST_LAYERS = ("mlp_extractor.policy_net.0.weight", "mlp_extractor.value_net.0.weight")


def warm_start(
    algo, venv, base: str | Path | None, *, memory, warmup: int | None = None, seed: int = 0
) -> dict[str, Any]:
    """Load the model at ``base`` (None: the shipped one) into ``algo`` (an SB3 PPO) and ``venv`` (its VecNormalize).

    Args:
        memory: the run's :class:`~asi_design.policy.memory.MemoryMap` (or None).
        warmup: steps per environment the model plays to measure its new inputs' statistics
            (None: one whole incident of the run's rules; 0: none, mean 0 and variance 1).
        seed: the warm-up's action draws (training keeps them at 0, whatever its own seed: the
            shipped model was made so).

    Returns:
        What the model's metadata records of the start: the base's path, command, steps and the
        SHA-256 of its weights (:func:`~asi_design.policy.adapted.weights_sha256`: of the arrays,
        so the same weights give the same hash whenever their file was written).

    Raises:
        ModelError: the base is missing or damaged, kept no full policy, or its inputs are not a
            prefix of the run's.
    """
    model = load_model(base)
    name = str(base) if base is not None else "shipped model"
    layout = input_layout(model)
    if layout.frames != 1:
        raise ModelError(f"{name}: --init-from takes a model of one frame (this one stacks {layout.frames})")
    if layout.memory is not None and layout.memory != memory:
        raise ModelError(
            f"{name}: its memory ({layout.memory.to_dict()}) differs from this run's; "
            "--init-from adds a memory to a model without one, or keeps the same memory"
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
            mean[old_dim:], var[old_dim:] = _measure(model, inner, steps, old_dim, seed)
    rms.mean, rms.var = mean, var
    rms.count = float(model.meta.get("obs_count") or 1e6)
    return {
        "model": name,
        "command": model.meta.get("command"),
        "steps": model.meta.get("steps"),
        "obs_dim": old_dim,
        "weights_sha256": weights_sha256(base),
        "warmup_steps_per_env": int(steps) if new_dim > old_dim else 0,
        "new_inputs_mean": [round(float(x), 6) for x in mean[old_dim:]],
        "new_inputs_var": [round(float(x), 6) for x in var[old_dim:]],
    }


def _measure(model, venv, steps: int, old_dim: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and variance of the inputs past ``old_dim`` over ``steps`` steps of ``model`` playing in ``venv``."""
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
    return mean, np.maximum(squares / n - mean * mean, 1e-4)
