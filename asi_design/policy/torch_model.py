"""The shooter's actor as a torch module: for training, resuming and interop with stable-baselines3.

Evaluation never needs this module (the PPO shooter runs the numpy copy of the same weights,
:mod:`asi_design.policy.model`); it reads a model's ``.pt`` with
``torch.load(weights_only=True)``, so a file carrying a pickle payload is refused, and checks
the tensors against the metadata exactly as the numpy loader checks the ``.npz``. Run as a
script it writes the ``.npz`` of a model saved before that file existed::

    python -m asi_design.policy.torch_model path/to/shooter.pt
"""

from __future__ import annotations

import pickle
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from asi_design.core.errors import ModelError
from asi_design.policy.model import ShooterModel, model_from_arrays, model_paths, read_metadata, save_arrays

__all__ = ["TorchShooterModel", "actor", "load_torch_model", "write_arrays"]


@dataclass(frozen=True, kw_only=True, eq=False)
class TorchShooterModel:
    """A model's actor as an ``nn.Module`` beside its checked numpy form (normaliser and metadata).

    Attributes:
        net: ``obs (normalised) -> action logits``; plain torch, no SB3 needed to run it.
        model: the same weights as a :class:`~asi_design.policy.model.ShooterModel`.
    """

    net: nn.Module
    model: ShooterModel

    @property
    def meta(self) -> dict[str, Any]:
        return self.model.meta

    @property
    def obs_dim(self) -> int:
        return self.model.obs_dim

    @property
    def obs_mean(self) -> np.ndarray:
        return self.model.obs_mean

    @property
    def obs_var(self) -> np.ndarray:
        return self.model.obs_var

    @torch.no_grad()
    def action_probs(self, obs: np.ndarray) -> np.ndarray:
        """Probabilities computed by torch in float32 (the numpy model computes them in float64)."""
        logits = self.net(torch.from_numpy(self.model.normalise(obs)))
        return torch.softmax(logits, dim=-1).double().numpy()


def actor(obs_dim: int, hidden: list[int], n_actions: int) -> nn.Sequential:
    """The actor network: linear layers with tanh between them, named ``0``, ``2``, ... as SB3 names them."""
    layers: list[nn.Module] = []
    last = obs_dim
    for h in hidden:
        layers += [nn.Linear(last, h), nn.Tanh()]
        last = h
    layers.append(nn.Linear(last, n_actions))
    return nn.Sequential(*layers)


def load_torch_model(path: str | Path | None = None) -> TorchShooterModel:
    """Load a model's ``.pt`` (or folder holding ``shooter.pt``) as a torch module; the shipped one for None.

    Raises:
        ModelError: missing files, a pickle payload or other non-tensor content, a shape mismatch.
    """
    _, pt, meta_path = model_paths(path)
    meta = read_metadata(meta_path, pt, shipped=path is None)
    try:
        state = torch.load(pt, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "pickled objects"
        raise ModelError(f"{pt}: refused to load: the file holds more than tensors ({first[:160]})") from None
    except Exception as exc:  # torch raises RuntimeError and friends for corrupt archives
        raise ModelError(
            f"{pt}: unreadable model file ({exc.__class__.__name__}: {str(exc).splitlines()[0][:160]})"
        ) from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ModelError(f"{pt}: expected a mapping of tensors")
    model = model_from_arrays(
        {k: v.detach().cpu().numpy() for k, v in state.items()}, meta, source=pt, meta_path=meta_path
    )
    net = actor(model.obs_dim, [int(h) for h in meta["hidden"]], model.n_actions)
    net.load_state_dict(state, strict=True)
    net.eval()
    return TorchShooterModel(net=net, model=model)


def write_arrays(path: str | Path) -> Path:
    """Write the ``.npz`` beside a model's ``.pt`` (for models saved before it existed); returns its path.

    The arrays are the ``.pt``'s tensors and the ``.json``'s normaliser, checked as :func:`load_torch_model` checks them.
    """
    npz, _, _ = model_paths(path)
    return save_arrays(npz, load_torch_model(path).model.arrays())


if __name__ == "__main__":  # pragma: no cover - a one-off conversion, tested through write_arrays
    for arg in sys.argv[1:]:
        print(write_arrays(arg))
