"""Canonical JSON: one spelling of a value, so equal configurations hash equal everywhere.

Run stores, results files and model metadata identify configurations by
:func:`config_hash`; the store keeps everything as :func:`canonical_json` text, so a file can be
read by anyone with ``sqlite3`` and never executes code when opened.

:func:`plain` is the one way the package turns its values (numpy numbers and arrays,
dataclasses, paths, shapely geometry) into JSON-native data: results and store files, model
and checkpoint metadata, element parameters and the YAML a plan is written as all go through it,
so a value is spelled the same in every file.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["NonFiniteError", "canonical_json", "config_hash", "plain"]


class NonFiniteError(ValueError):
    """A NaN or infinity met by ``plain(..., finite=True)``.

    Attributes:
        value: the number; where: its place in the value walked, as the YAML reader names
            places (``exits[1].width``), so a writer can say which number it could not write.
    """

    def __init__(self, value: float, where: str = ""):
        super().__init__(f"{where + ': ' if where else ''}non-finite number {value!r}")
        self.value, self.where = value, where

    def inside(self, head: str) -> NonFiniteError:
        """The same error one level up: ``head`` (a key, or ``[i]`` for an index) before its place."""
        where = head if not self.where else head + self.where if self.where.startswith("[") else f"{head}.{self.where}"
        return NonFiniteError(self.value, where)


def plain(obj: Any, *, finite: bool = False) -> Any:
    """JSON-native copy of ``obj``: numpy to Python, dataclasses to dicts, NaN/inf to ``None``.

    Non-finite floats become ``null`` because strict JSON has no NaN; a metric that could not be
    computed (no one harmed, so no time to first harm) reads back as ``None``, i.e. missing.
    Tuples become lists, sets sorted lists, mapping keys strings, paths strings, shapely
    geometry its WKT text (how a plan's element parameters are stored and hashed), and float
    and string subclasses (``numpy.float64``, ``numpy.str_``) Python floats and strings, so YAML
    can write the result too.

    Args:
        finite: refuse NaN and infinities instead, for a file where ``null`` would read back as
            something else (a plan's YAML: a missing width is another error than a NaN one).

    Raises:
        NonFiniteError: with ``finite``, a NaN or infinity (its ``where`` says where).
        TypeError: a value with no JSON form.
    """
    if obj is None or isinstance(obj, bool):
        return obj
    if isinstance(obj, str):
        return obj if type(obj) is str else str.__str__(obj)  # numpy.str_, a str enum: the text itself
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        if math.isfinite(obj):
            return obj if type(obj) is float else float(obj)
        if finite:
            raise NonFiniteError(float(obj))
        return None
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biu" or (obj.dtype.kind == "f" and np.isfinite(obj).all()):
            return obj.tolist()
        return plain(obj.tolist(), finite=finite)
    if isinstance(obj, np.generic):
        return plain(obj.item(), finite=finite)
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            try:
                out[str(k)] = plain(v, finite=finite)
            except NonFiniteError as exc:
                raise exc.inside(str(k)) from None
        return out
    if isinstance(obj, (list, tuple)):
        fast = _finite_floats(obj)
        if fast is not None:
            return fast
        items = []
        for i, v in enumerate(obj):
            try:
                items.append(plain(v, finite=finite))
            except NonFiniteError as exc:
                raise exc.inside(f"[{i}]") from None
        return items
    if isinstance(obj, (set, frozenset)):
        return sorted(plain(v, finite=finite) for v in obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if getattr(type(obj), "PLAIN_BY_TO_DICT", False):  # a form of its own (SimConfig's later fields)
            return plain(obj.to_dict(), finite=finite)  # type: ignore[attr-defined]
        return plain(dataclasses.asdict(obj), finite=finite)
    if callable(getattr(obj, "to_dict", None)):
        return plain(obj.to_dict(), finite=finite)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    from shapely.geometry.base import BaseGeometry  # here, not above: only element parameters hold geometry

    if isinstance(obj, BaseGeometry):
        return obj.wkt
    raise TypeError(f"cannot store a {type(obj).__name__} as JSON")


_PAIR = (list, tuple)


def _finite_floats(seq: list | tuple) -> list | None:
    """``plain(seq)`` for a long list of finite Python floats or ``[x, y]`` float pairs, else ``None``.

    Episode records carry trajectories of thousands of points; walking them one ``plain`` call a
    number was most of the time a batch spent storing its runs. The result is exactly what the
    walk gives (floats kept, tuples made lists), only checked in bulk.
    """
    if len(seq) < 16:
        return None
    head = seq[0]
    if type(head) is float:
        if all(type(v) is float for v in seq) and np.isfinite(np.array(seq)).all():
            return list(seq)
        return None
    pairs = (
        type(head) in _PAIR
        and len(head) == 2
        and all(type(p) in _PAIR and len(p) == 2 and type(p[0]) is float and type(p[1]) is float for p in seq)
    )
    if pairs and np.isfinite(np.array(seq)).all():
        return [[p[0], p[1]] for p in seq]
    return None


def canonical_json(obj: Any) -> str:
    """The one JSON spelling of ``obj`` (sorted keys, no spaces), so equal data hash equal."""
    return json.dumps(plain(obj), sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def config_hash(config: Any) -> str:
    """SHA-256 of :func:`canonical_json`: identifies a configuration across processes and machines."""
    return hashlib.sha256(canonical_json(config).encode("utf-8")).hexdigest()
