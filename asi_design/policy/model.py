"""Shooter model files: plain arrays plus JSON, read without unpickling anything or importing torch.

A model is three files side by side, written together by :func:`save_model`:

- ``NAME.npz``: the actor's weights and biases (``0.weight``, ``0.bias``, ``2.weight``, ... in
  the layout of torch's ``nn.Linear``) and the observation normaliser (``obs_mean``,
  ``obs_var``), all float32, read with ``np.load(allow_pickle=False)``. This is what the PPO
  shooter runs on (compiled, :mod:`asi_design.policy.actor`, with :meth:`ShooterModel.action_probs`
  in numpy as its reference), so evaluating a design never loads torch (about 2-4 s of imports).
- ``NAME.json``: everything else: network shape, the normaliser as training wrote it,
  simulator configuration, and how the model was trained (command, seed, steps, package
  versions).
- ``NAME.pt``: a ``torch.save`` of the same tensors, for training, resuming and interop with
  stable-baselines3; :mod:`asi_design.policy.torch_model` reads it with
  ``torch.load(weights_only=True)``, so a file carrying a pickle payload is refused there too.
- ``NAME.policy.npz`` (models trained from version 0.1 with issue 17 on): the whole SB3 policy,
  actor and critic, by its state-dict names, plain float32 arrays; ``asi-design export-model``
  (:mod:`asi_design.policy.export`) turns it into an SB3 zip that goes on training. A model
  without it (the shipped one) exports with a freshly initialised critic.

The shipped model lives in ``asi_design/models/``.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numba
import numpy as np

from asi_design.core.canonical import plain
from asi_design.core.errors import ModelError
from asi_design.core.files import atomic_output
from asi_design.policy.memory import MemoryMap

__all__ = [
    "MODEL_FORMAT",
    "InputLayout",
    "ShooterModel",
    "actor_state_from_sb3",
    "input_layout",
    "load_model",
    "model_from_arrays",
    "model_paths",
    "policy_state_path",
    "read_metadata",
    "save_arrays",
    "save_model",
    "save_retrained",
    "shipped_model_path",
]

MODEL_FORMAT = 1
_SHIPPED = "shooter"
_NORMALISER = ("obs_mean", "obs_var")


@dataclass(frozen=True, kw_only=True, eq=False)
class ShooterModel:
    """An actor network (as arrays) and the observation normaliser it was trained with.

    Attributes:
        layers: ``(weight, bias)`` per linear layer, float32, weight shaped ``(out, in)`` as in
            torch; tanh between layers, the last layer gives the action logits.
        obs_mean, obs_var: VecNormalize running statistics.
        meta: the JSON metadata (training command, seed, steps, versions, sim config).
    """

    layers: tuple[tuple[np.ndarray, np.ndarray], ...]
    obs_mean: np.ndarray
    obs_var: np.ndarray
    clip_obs: float
    epsilon: float
    meta: dict[str, Any]
    _f64: tuple[tuple[np.ndarray, np.ndarray], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # float64 copies, transposed to (in, out) for _dense's inner loop.
        object.__setattr__(
            self, "_f64", tuple((np.ascontiguousarray(w.T, np.float64), b.astype(np.float64)) for w, b in self.layers)
        )

    @property
    def obs_dim(self) -> int:
        return int(self.obs_mean.shape[0])

    @property
    def n_actions(self) -> int:
        return int(self.layers[-1][1].shape[0])

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        x = (np.asarray(obs, np.float32) - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon)
        return np.clip(x, -self.clip_obs, self.clip_obs).astype(np.float32)

    def action_probs(self, obs: np.ndarray) -> np.ndarray:
        """Action probabilities, float64 ``(E, n_actions)``, from raw observations ``(E, obs_dim)``.

        float64 on the float32 weights, each layer by :func:`_dense`: torch's float32 result is
        within ~1e-7 of it (tests check 1e-6).
        """
        h = self.normalise(obs).astype(np.float64)
        last = len(self._f64) - 1
        for k, (wt, b) in enumerate(self._f64):
            h = _dense(h, wt, b)
            if k < last:
                np.tanh(h, out=h)
        h -= h.max(axis=1, keepdims=True)
        np.exp(h, out=h)
        h /= h.sum(axis=1, keepdims=True)
        return h

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of the ``.npz`` file (layer tensors by their torch names, and the normaliser)."""
        out = {}
        for k, (w, b) in enumerate(self.layers):
            out[f"{2 * k}.weight"], out[f"{2 * k}.bias"] = w, b
        return {**out, "obs_mean": self.obs_mean, "obs_var": self.obs_var}


@numba.njit(cache=True, nogil=True)
def _dense(h: np.ndarray, wt: np.ndarray, b: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """``b + h @ wt`` with each output summed in input order: one thread, no BLAS.

    numpy's ``@`` hands these small products to OpenBLAS, whose threads then fight the
    simulator's OpenMP threads for the cores: 7-12 ms a call on the shared 2-core machine under
    load, against 0.2-0.4 ms here. The fixed order (no FMA contraction, no reassociation)
    also makes the sampled actions the same on any CPU and BLAS.
    """
    n, d_in = h.shape
    d_out = wt.shape[1]
    out = np.empty((n, d_out))
    acc = np.empty(d_out)
    for i in range(n):
        acc[:] = b
        for k in range(d_in):
            x = h[i, k]
            for j in range(d_out):
                acc[j] += x * wt[k, j]
        out[i] = acc
    return out


def actor_state_from_sb3(policy_state: Mapping[str, Any], hidden: list[int]) -> dict[str, Any]:
    """Map an SB3 ``ActorCriticPolicy`` state dict onto the actor's layer names (``0.weight`` ...)."""
    out: dict[str, Any] = {}
    for k in range(len(hidden)):
        for part in ("weight", "bias"):
            out[f"{2 * k}.{part}"] = policy_state[f"mlp_extractor.policy_net.{2 * k}.{part}"]
    for part in ("weight", "bias"):
        out[f"{2 * len(hidden)}.{part}"] = policy_state[f"action_net.{part}"]
    return out


def _numpy(value: Any) -> np.ndarray:
    """A tensor (detached, on the CPU) or array-like as a float32 array."""
    if hasattr(value, "detach"):
        value = value.detach().cpu().numpy()
    return np.asarray(value, np.float32)


def save_model(
    path: str | Path,
    *,
    policy_state: Mapping[str, Any],
    obs_mean: np.ndarray,
    obs_var: np.ndarray,
    meta: dict[str, Any],
    clip_obs: float = 10.0,
    epsilon: float = 1e-8,
    full_policy: Mapping[str, Any] | None = None,
    obs_count: float | None = None,
) -> Path:
    """Write ``path`` (``.pt``) and its ``.npz`` and ``.json`` siblings; returns the ``.pt`` path.

    Args:
        policy_state: the actor's tensors (or arrays) by layer name, as :func:`actor_state_from_sb3` gives them.
        full_policy: the whole SB3 policy state dict (actor and critic), written as
            ``NAME.policy.npz`` (:func:`policy_state_path`) so the model exports completely.
        obs_count: the observations the normaliser's statistics stand for (VecNormalize's count).
    """
    import torch  # the .pt is torch's own format; only training, where torch is loaded anyway, saves models

    npz, pt, meta_path = model_paths(path)
    meta = dict(meta)
    meta.update(
        {
            "format": MODEL_FORMAT,
            "obs_mean": plain(np.asarray(obs_mean, np.float64)),
            "obs_var": plain(np.asarray(obs_var, np.float64)),
            "clip_obs": float(clip_obs),
            "epsilon": float(epsilon),
        }
    )
    if obs_count is not None:
        meta["obs_count"] = float(obs_count)
    if full_policy is not None:
        meta["sb3_policy"] = {
            "file": policy_state_path(pt).name,
            "algorithm": "PPO",
            "policy": "MlpPolicy",
            "tensors": sorted(full_policy),
        }
        save_arrays(policy_state_path(pt), {k: _numpy(v) for k, v in full_policy.items()}, suffix=".policy.npz")
    arrays = {k: _numpy(v) for k, v in policy_state.items()}
    # The normaliser as the shooter reads it: float32 of the JSON's values, so the two files agree exactly.
    arrays.update({k: np.asarray(meta[k], np.float32) for k in _NORMALISER})
    save_arrays(npz, arrays)
    tensors = {
        k: torch.from_numpy(v.copy()) if not hasattr(v, "detach") else v.detach().cpu().clone()
        for k, v in policy_state.items()
    }
    with atomic_output(pt) as tmp:
        torch.save(tensors, tmp)
    with atomic_output(meta_path) as tmp:
        tmp.write_text(json.dumps(meta, indent=2, sort_keys=True) + "\n")
    return pt


def save_retrained(base: ShooterModel, path: str | Path, *, policy: Mapping[str, Any], meta: dict[str, Any]) -> Path:
    """Write a whole SB3 ``policy`` trained on from ``base``, with ``base``'s normaliser (see :func:`save_model`).

    Fine-tuning on a site (:mod:`asi_design.policy.adapt`) and teaching the actor
    (:mod:`asi_design.policy.imitate`) change the weights, never what the inputs are scaled by.
    """
    return save_model(
        path,
        policy_state=actor_state_from_sb3(policy, [int(h) for h in base.meta["hidden"]]),
        obs_mean=base.obs_mean,
        obs_var=base.obs_var,
        meta=meta,
        clip_obs=base.clip_obs,
        epsilon=base.epsilon,
        full_policy=policy,
        obs_count=base.meta.get("obs_count"),
    )


def save_arrays(path: str | Path, arrays: Mapping[str, np.ndarray], *, suffix: str = ".npz") -> Path:
    """Write a model's ``.npz`` (plain float32 arrays, no pickles) atomically; returns its path."""
    npz = Path(path) if str(path).endswith(suffix) else Path(path).with_suffix(suffix)
    with atomic_output(npz) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, **{k: np.asarray(v, np.float32) for k, v in arrays.items()})
    return npz


@dataclass(frozen=True)
class InputLayout:
    """How a model's input is made from the simulator's observations (see :func:`input_layout`)."""

    frames: int  # observations seen at once (TrainConfig.frame_stack; 1 for most models)
    memory: MemoryMap | None  # the visit memory appended to each observation (TrainConfig.memory_map)
    sensor_dim: int  # the simulator's observation values per step


def input_layout(model) -> InputLayout:
    """The input layout of ``model``: anything with ``obs_dim`` and ``meta``, as the PPO shooter accepts."""
    frames = max(1, int(model.meta.get("frame_stack", 1) or 1))
    spec = model.meta.get("memory_map")
    memory = MemoryMap.from_dict(spec) if spec else None
    return InputLayout(frames=frames, memory=memory, sensor_dim=model.obs_dim // frames - (memory.dim if memory else 0))


def shipped_model_path() -> Path:
    """The model that ships with the package (``asi_design/models/shooter.pt``)."""
    return Path(str(resources.files("asi_design") / "models" / f"{_SHIPPED}.pt"))


def policy_state_path(path: str | Path | None = None) -> Path:
    """Where a model keeps its full SB3 policy: ``NAME.policy.npz`` beside ``NAME.npz``."""
    npz, _, _ = model_paths(path)
    return npz.with_name(npz.stem + ".policy.npz")


def model_paths(path: str | Path | None = None) -> tuple[Path, Path, Path]:
    """``(npz, pt, json)`` of the model at ``path``: any of its files, or a folder holding ``shooter.*``."""
    base = shipped_model_path() if path is None else Path(path)
    if base.is_dir():
        base = base / f"{_SHIPPED}.pt"
    if base.suffix not in (".pt", ".npz", ".json"):
        base = base.with_name(base.name + ".pt")
    return base.with_suffix(".npz"), base.with_suffix(".pt"), base.with_suffix(".json")


def read_metadata(meta_path: Path, weights: Path, *, shipped: bool = False) -> dict[str, Any]:
    """The model's JSON metadata, checked for being an asi-design model of this format.

    Raises:
        ModelError: ``weights`` or the metadata missing, unreadable metadata, another format.
    """
    if not weights.exists():
        hint = (
            " (the package was installed without its model: reinstall, or train one with `asi-design train`)"
            if shipped
            else ""
        )
        raise ModelError(f"{weights}: model file not found{hint}")
    if not meta_path.exists():
        raise ModelError(f"{meta_path}: model metadata not found next to {weights.name}")
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelError(f"{meta_path}: unreadable model metadata ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != MODEL_FORMAT:
        raise ModelError(
            f"{meta_path}: not an asi-design model (format {meta.get('format') if isinstance(meta, dict) else '?'}, expected {MODEL_FORMAT})"
        )
    return meta


def model_from_arrays(
    arrays: Mapping[str, np.ndarray], meta: dict[str, Any], *, source: Path, meta_path: Path
) -> ShooterModel:
    """Check ``arrays`` (layer tensors by name; the normaliser optional) against ``meta`` and build the model.

    Raises:
        ModelError: names, shapes or values that do not match the metadata, naming ``source``.
    """
    try:
        hidden = [int(h) for h in meta["hidden"]]
        obs_dim, n_actions = int(meta["obs_dim"]), int(meta["n_actions"])
        mean = np.asarray(meta["obs_mean"], np.float32)
        var = np.asarray(meta["obs_var"], np.float32)
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(f"{meta_path}: model metadata incomplete ({exc.__class__.__name__}: {exc})") from None
    sizes = [obs_dim, *hidden, n_actions]
    want = {
        f"{2 * k}.{part}": (sizes[k + 1], sizes[k]) if part == "weight" else (sizes[k + 1],)
        for k in range(len(sizes) - 1)
        for part in ("weight", "bias")
    }
    names = set(arrays) - set(_NORMALISER)
    if names != set(want):
        extra, missing = sorted(names - set(want)), sorted(set(want) - names)
        raise ModelError(
            f"{source}: model does not match its metadata (missing {missing or 'none'}, unexpected {extra or 'none'})"
        )
    for name, shape in want.items():
        a = arrays[name]
        if a.shape != shape or a.dtype.kind != "f" or not np.all(np.isfinite(a)):
            raise ModelError(
                f"{source}: model does not match its metadata ({name}: {a.dtype} {tuple(a.shape)}, "
                f"expected finite floats {shape})"
            )
    if mean.shape != (obs_dim,) or var.shape != (obs_dim,) or not np.all(np.isfinite(mean)) or not np.all(var >= 0):
        raise ModelError(f"{meta_path}: observation normaliser has the wrong shape or non-finite values")
    for key, value in (("obs_mean", mean), ("obs_var", var)):
        if key in arrays and not np.array_equal(np.asarray(arrays[key], np.float32), value):
            raise ModelError(
                f"{source}: its {key} differs from {meta_path.name}'s: the files belong to different models"
            )
    layers = tuple(
        (np.asarray(arrays[f"{2 * k}.weight"], np.float32), np.asarray(arrays[f"{2 * k}.bias"], np.float32))
        for k in range(len(sizes) - 1)
    )
    return ShooterModel(
        layers=layers,
        obs_mean=mean,
        obs_var=var,
        clip_obs=float(meta.get("clip_obs", 10.0)),
        epsilon=float(meta.get("epsilon", 1e-8)),
        meta=meta,
    )


def load_model(path: str | Path | None = None) -> ShooterModel:
    """Load a model (its ``.npz``, ``.pt`` or ``.json``, or a folder holding ``shooter.*``); the shipped one for None.

    Reads the ``.npz`` with ``allow_pickle=False`` and the ``.json``; never imports torch.

    Raises:
        ModelError: missing files, a pickle payload or other non-array content, a shape mismatch.
    """
    npz, pt, meta_path = model_paths(path)
    if not npz.exists() and pt.exists():
        raise ModelError(
            f"{npz}: model arrays not found next to {pt.name} (a model saved before the .npz "
            f"existed): write them with `python -m asi_design.policy.torch_model {pt}`"
        )
    meta = read_metadata(meta_path, npz, shipped=path is None)
    if not zipfile.is_zipfile(npz):
        raise ModelError(f"{npz}: unreadable model file (not an .npz archive)")
    try:
        with open(npz, "rb") as fh, np.load(fh, allow_pickle=False) as data:  # closed even when numpy raises
            arrays = {name: data[name] for name in data.files}
    except ValueError as exc:
        if "pickle" in str(exc) or "Object arrays" in str(exc):  # numpy refusing pickled content
            raise ModelError(
                f"{npz}: refused to load: the file holds more than plain arrays ({str(exc)[:160]})"
            ) from None
        raise ModelError(f"{npz}: unreadable model file (ValueError: {str(exc)[:160]})") from None
    except Exception as exc:  # BadZipFile, OSError, EOFError, zlib.error and friends for a damaged archive
        first = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else "truncated"
        raise ModelError(f"{npz}: unreadable model file ({exc.__class__.__name__}: {first})") from None
    return model_from_arrays(arrays, meta, source=npz, meta_path=meta_path)
