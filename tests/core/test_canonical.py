"""``core.canonical.plain``: the one JSON-ifier, and the spellings the files that use it keep."""

from __future__ import annotations

import enum
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from asi_design.core.canonical import NonFiniteError, canonical_json, plain


class _Colour(enum.StrEnum):
    RED = "red"


def test_numpy_values_are_spelled_as_the_python_ones_they_stand_for():
    """numpy scalars and arrays give the JSON of the Python numbers (model and checkpoint files
    wrote ``[float(x) for x in a]`` and ``a.tolist()`` before: the same text)."""
    a = np.array([0.1, 1 / 3, 2.5e-9], np.float64)
    assert json.dumps(plain(a)) == json.dumps([float(x) for x in a]) == json.dumps(a.tolist())
    f32 = np.array([0.1, 0.7], np.float32)
    assert json.dumps(plain(f32)) == json.dumps([float(x) for x in f32])
    values = plain({"f": np.float64(2.5), "i": np.int32(3), "b": np.bool_(True), "s": np.str_("x"), "e": _Colour.RED})
    assert values == {"f": 2.5, "i": 3, "b": True, "s": "x", "e": "red"}
    assert [type(v) for v in values.values()] == [float, int, bool, str, str]  # YAML can write every one


def test_geometry_paths_sets_and_tuples():
    """Element parameters may hold shapely geometry: its WKT, as the plan's element hashes spell it."""
    box = shapely.box(0, 0, 2, 1)
    assert plain({"area": box, "at": (1, 2), "tags": {"b", "a"}, "file": Path("/x/y.yaml")}) == {
        "area": box.wkt,
        "at": [1, 2],
        "tags": ["a", "b"],
        "file": "/x/y.yaml",
    }
    with pytest.raises(TypeError, match="cannot store a object"):
        plain({"x": object()})


def test_non_finite_numbers_are_null_or_refused_where_they_are():
    data = {"exits": [{"width": 1.0}, {"at": (15, 0), "width": math.nan}], "xs": np.array([1.0, np.inf])}
    assert plain(data) == {"exits": [{"width": 1.0}, {"at": [15, 0], "width": None}], "xs": [1.0, None]}
    assert canonical_json(data) == '{"exits":[{"width":1.0},{"at":[15,0],"width":null}],"xs":[1.0,null]}'
    with pytest.raises(NonFiniteError, match=r"^exits\[1\]\.width: non-finite number nan$") as err:
        plain(data, finite=True)
    assert math.isnan(err.value.value) and err.value.where == "exits[1].width"
    with pytest.raises(NonFiniteError) as err:
        plain({"xs": np.array([1.0, np.inf])}, finite=True)
    assert err.value.where == "xs[1]" and err.value.value == math.inf
    with pytest.raises(NonFiniteError) as err:
        plain([[0.0, 1.0]] * 20 + [[0.0, -math.inf]], finite=True)  # past the fast path for long float lists
    assert err.value.where == "[20][1]"
    assert plain([[0.0, 1.0]] * 20, finite=True) == [[0.0, 1.0]] * 20
