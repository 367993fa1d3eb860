"""An adapted shooter's folder: where ``--adapt`` keeps it, what it records, and whether it can be reused.

``--adapt STEPS`` (:mod:`asi_design.policy.adapt`) fine-tunes a model on the plan it is about
to evaluate and writes it into the report folder as ``<out>/ppo-adapted/``: the model files
every learned shooter has (``shooter.npz`` + ``.json``, read without unpickling; ``.pt`` and
``.policy.npz`` to go on training) and ``adapt.json``, what it was trained from and on (the
*settings*: base model fingerprint, steps, seed, fine-tuning knobs, the worlds and the rules),
how long it took and the hash of its weights. A later run in the same folder reuses the model
when the settings hash agrees (:func:`reusable`). Nothing here imports torch, so resuming a
report never loads it.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.core.canonical import config_hash
from asi_design.core.errors import ModelError
from asi_design.policy.model import model_paths

__all__ = [
    "ADAPTED_NAME",
    "ADAPT_INFO",
    "read_adaptation",
    "reusable",
    "settings_changes",
    "settings_hash",
    "weights_sha256",
]

ADAPTED_NAME = "ppo-adapted"
"""The adapted shooter's folder in a report folder, and its name in ``--shooters`` and in tables."""

ADAPT_INFO = "adapt.json"


def settings_hash(settings: Mapping[str, Any]) -> str:
    return config_hash(dict(settings))[:16]


def weights_sha256(folder: str | Path) -> str:
    """SHA-256 of the model's arrays (names, dtypes, shapes and bytes, in name order).

    The arrays, not the ``.npz`` file: a zip archive stamps each member with the time it was
    written, so two identical trainings give different files but the same hash here.
    """
    npz, _, _ = model_paths(folder)
    h = hashlib.sha256()
    with open(npz, "rb") as fh, np.load(fh, allow_pickle=False) as data:
        for name in sorted(data.files):
            a = np.ascontiguousarray(data[name])
            h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
            h.update(a.tobytes())
    return h.hexdigest()


def read_adaptation(folder: str | Path) -> dict[str, Any] | None:
    """``folder/adapt.json``, or ``None`` when the folder holds no adapted model.

    Raises:
        ModelError: the record is unreadable, or the weights no longer match its hash.
    """
    path = Path(folder) / ADAPT_INFO
    if not path.exists():
        return None
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
        recorded = str(info["weights_sha256"])
        info["settings"]["steps"]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ModelError(
            f"{path}: unreadable adaptation record ({exc.__class__.__name__}: {exc}); "
            "delete the folder or rerun with --restart"
        ) from None
    try:
        actual = weights_sha256(folder)
    except (OSError, ValueError) as exc:
        raise ModelError(
            f"{folder}: adapted model unreadable ({exc.__class__.__name__}); rerun with --restart"
        ) from None
    if actual != recorded:
        raise ModelError(
            f"{model_paths(folder)[0]}: weights differ from those {path.name} records (changed since "
            "training); rerun with --restart to train it again"
        )
    return info


def reusable(info: Mapping[str, Any] | None, settings: Mapping[str, Any]) -> bool:
    """Whether the recorded adaptation was made with exactly ``settings``."""
    return info is not None and info.get("settings_hash") == settings_hash(settings)


def settings_changes(info: Mapping[str, Any], settings: Mapping[str, Any]) -> list[str]:
    """What differs between the recorded settings and ``settings``, in words (for the refusal)."""
    old = info.get("settings", {})
    out = []
    for key in sorted(set(old) | set(settings)):
        a, b = old.get(key), settings.get(key)
        if config_hash(a) != config_hash(b):
            out.append(f"{key} {a} -> {b}" if key in ("steps", "seed", "base") else key)
    return out
