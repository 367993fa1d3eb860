"""Small random policies over a memory, for the tests that play whole incidents with one."""

from __future__ import annotations

import numpy as np


def random_model(spec, *, seed: int, steer: int | None = None):
    """A two-layer :class:`~asi_design.policy.model.ShooterModel` reading ``spec``'s memory after the sensor.

    ``steer``: only the last ``steer`` inputs move the first layer (weights x 3), so those values
    alone choose the actions; None: every input does.
    """
    from asi_design.policy.model import ShooterModel
    from asi_design.sim import SimConfig

    d = SimConfig().obs_dim + spec.dim
    rng = np.random.default_rng(seed)
    if steer is None:
        w1 = rng.normal(size=(16, d)).astype(np.float32)
    else:
        w1 = np.zeros((16, d), np.float32)
        w1[:, -steer:] = rng.normal(size=(16, steer)) * 3
    layers = (
        (w1, np.zeros(16, np.float32)),
        (rng.normal(size=(5, 16)).astype(np.float32), np.zeros(5, np.float32)),
    )
    return ShooterModel(
        layers=layers,
        obs_mean=np.zeros(d, np.float32),
        obs_var=np.ones(d, np.float32),
        clip_obs=10.0,
        epsilon=1e-8,
        meta={"memory_map": spec.to_dict()},
    )
