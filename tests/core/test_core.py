"""The ground floor: one home for the shared defaults, typed package, canonical hashes, streams."""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from asi_design.core import defaults
from asi_design.core.canonical import canonical_json, config_hash
from asi_design.core.errors import ConfigError
from asi_design.core.files import atomic_folder
from asi_design.core.streams import episode_uniforms
from asi_design.testing import reference_plan
from asi_design.world.raster import rasterize

ROOT = Path(__file__).resolve().parents[2]


def test_package_is_typed_and_ships_its_marker():
    assert resources.files("asi_design").joinpath("py.typed").is_file()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in data["tool"]["setuptools"]["package-data"]["asi_design"]


@pytest.mark.parametrize(
    "cell, ok",
    [
        (0.25, True),
        (0.05, True),
        (2.0, True),
        (0.049, False),
        (2.01, False),
        (math.nan, False),
        ("0.25", False),
        (True, False),
    ],
)
def test_one_cell_range_for_every_layer(cell, ok, run_cli, small_yaml):
    assert (defaults.cell_problem(cell) is None) is ok
    if ok:
        assert rasterize(reference_plan(), cell=cell).cell == pytest.approx(cell)
        return
    with pytest.raises(ConfigError, match="cell"):
        rasterize(reference_plan(), cell=cell)
    if isinstance(cell, float) and math.isfinite(cell):  # the command line says the same, before any work
        res = run_cli("simulate", small_yaml, "--cell", str(cell), "--shooter", "greedy")
        assert res.code == 2 and f"expected a cell size within 0.05-2 m, got {cell:g}" in res.err


def test_canonical_json_is_one_spelling():
    a = {"b": [1, 2.5, np.float64(3.0)], "a": {"y": math.nan, "x": np.int64(4)}}
    b = {"a": {"x": 4, "y": None}, "b": [1, 2.5, 3.0]}
    assert canonical_json(a) == canonical_json(b) == '{"a":{"x":4,"y":null},"b":[1,2.5,3.0]}'
    assert config_hash(a) == config_hash(b) != config_hash({"a": {"x": 5}})


def test_episode_uniforms_depend_on_key_step_and_stream_only():
    class State:
        def __init__(self, keys, steps):
            self.episode_key = np.asarray(keys, np.uint64)
            self.episode_step = np.asarray(steps, np.int64)

    u = episode_uniforms(State([1, 2, 3], [0, 0, 5]), 7)
    assert u.shape == (3,) and ((u >= 0) & (u < 1)).all() and len(set(u.tolist())) == 3
    # the same (key, step) gives the same number wherever it sits in the batch
    v = episode_uniforms(State([3, 9, 1], [5, 0, 0]), 7)
    assert v[0] == u[2] and v[2] == u[0]
    assert episode_uniforms(State([1], [0]), 8)[0] != u[0]  # another stream, another number


def test_atomic_folder_replaces_on_success_and_leaves_the_old_one_on_failure(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    (target / "old.txt").write_text("old")
    with atomic_folder(target) as tmp:
        assert tmp.parent == tmp_path and tmp != target and not any(tmp.iterdir())
        (tmp / "new.txt").write_text("new")
    assert sorted(p.name for p in target.iterdir()) == ["new.txt"]
    with pytest.raises(RuntimeError), atomic_folder(target) as tmp:
        (tmp / "half.txt").write_text("half")
        raise RuntimeError("stopped")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary folder left behind
    assert (target / "new.txt").read_text() == "new"
