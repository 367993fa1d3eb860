"""``TrainConfig``'s ranges as field metadata: every bound enforced, the recorded form unchanged.

The ranges are written out here apart from ``asi_design/policy/config.py`` and probed just
outside (refused, ``train: <field> ...``) and just inside (accepted) each bound.
"""

from __future__ import annotations

import dataclasses

import pytest

from asi_design.core.canonical import config_hash
from asi_design.core.errors import AsiDesignError
from asi_design.core.fields import specs
from asi_design.policy.config import TrainConfig
from tests.sim.test_config_fields import _r, probes

# config_hash(TrainConfig().to_dict()) and of a fine-tuning run, as recorded in model metadata
# (shooter.json's train_config) before the ranges moved into metadata.
PINNED_DEFAULT = "37bd744f4d27cf93947ce743f7fd8913d8d12d0d63b3d681489721153a050634"
PINNED_FINE_TUNE = "6c69e4c4f030eb9199aad8d3d271887ed0f4acbd8527ed09849f698625d472fe"

COUNT, POS, NONNEG, UNIT, FLAG = _r("whole", 1), _r("num", 0, lo_in=False), _r("num", 0), _r("num", 0, 1), _r("flag")
TRAIN_RANGES = {
    "steps": COUNT,
    "n_envs": COUNT,
    "n_steps": COUNT,
    "batch_size": COUNT,
    "n_epochs": COUNT,
    "learning_rate": POS,
    "learning_rate_final": NONNEG,
    "clip_range": POS,
    "clip_range_final": NONNEG,
    "ent_coef": NONNEG,
    "ent_coef_final": NONNEG,
    "gamma": UNIT,
    "gae_lambda": UNIT,
    "hidden": _r("list", 1),
    "layouts": COUNT,
    "layout_seed": _r("whole", 0),
    "occupants_range": _r("pair", 0),
    "preset": {**_r("choice"), "options": ("default", "paper")},
    "episode": {**_r("choice"), "options": ("incident", "study")},
    "frame_stack": COUNT,
    "curriculum": {**_r("choice"), "options": ("office", "mixed", "halls", "buildings", "storeys", "furnished")},
    "memory_map": FLAG,
    "memory_sight": FLAG,
    "memory_stairs": FLAG,
    "memory_rooms": FLAG,
    "room_portals": FLAG,
    "sight_walk": FLAG,
    "ray_walk": FLAG,
    "furniture_rays": FLAG,
    "tune": {**_r("choice"), "options": ("all", "new-inputs")},
    "init_from": _r("text", opt=True),
    "init_warmup": _r("whole", 0, opt=True),
    "cell": _r("num", 0.05, 2.0),
    "seed": _r("whole", 0),
    "summary_every": COUNT,
    "checkpoint_every": COUNT,
    "keep_checkpoints": COUNT,
    "torch_threads": COUNT,
}
BASE = {"batch_size": 1}  # so any n_envs and n_steps make whole batches


def test_every_train_field_has_a_range_and_a_written_out_expectation():
    names = [f.name for f in dataclasses.fields(TrainConfig)]
    assert sorted(names) == sorted(TRAIN_RANGES) and [n for n, _ in specs(TrainConfig)] == names


@pytest.mark.parametrize(
    "name, value, ok", [pytest.param(n, v, ok, id=f"{n}={v!r}") for n, r in TRAIN_RANGES.items() for v, ok in probes(r)]
)
def test_every_train_range_is_enforced_at_its_bounds(name, value, ok):
    needs = {
        "tune": {"init_from": "shipped"},
        "room_portals": {"memory_rooms": True},
        "sight_walk": {"memory_sight": True},
        "ray_walk": {"memory_sight": True},
        "furniture_rays": {"memory_sight": True},
    }
    options = BASE | {name: value} | needs.get(name, {})
    if ok:
        assert getattr(TrainConfig(**options), name) == value
    else:
        lead = rf"^train: unknown {name} " if TRAIN_RANGES[name]["kind"] == "choice" else rf"^train: {name} "
        with pytest.raises(AsiDesignError, match=lead):
            TrainConfig(**options)


def test_messages_and_the_rules_across_fields():
    with pytest.raises(AsiDesignError, match=r"^train: unknown preset 'papr' \(did you mean 'paper'\?\)$"):
        TrainConfig(preset="papr")
    with pytest.raises(AsiDesignError, match=r"^train: unknown curriculum 'campus'"):
        TrainConfig(curriculum="campus")
    with pytest.raises(AsiDesignError, match=r"^train: steps must be a whole number >= 1, got 0$"):
        TrainConfig(steps=0)
    with pytest.raises(AsiDesignError, match=r"^train: gamma must be a number within \[0, 1\], got 1.01$"):
        TrainConfig(gamma=1.01)
    with pytest.raises(AsiDesignError, match="must be a multiple of batch_size"):
        TrainConfig(n_envs=3, n_steps=64, batch_size=2048)
    assert TrainConfig(n_envs=32, n_steps=64, batch_size=2048).batch_size == 2048  # 2048 = 32 x 64
    with pytest.raises(AsiDesignError, match=r"a memory .* and a frame stack together"):
        TrainConfig(memory_sight=True, frame_stack=2)
    assert TrainConfig(memory_map=True, frame_stack=1).memory() is not None
    with pytest.raises(AsiDesignError, match=r"^train: --room-portals aims the room values: it needs --memory-rooms$"):
        TrainConfig(memory_map=True, room_portals=True)
    aimed = TrainConfig(memory_rooms=True, room_portals=True)
    assert aimed.memory().room_portals and aimed.to_dict()["room_portals"] is True
    assert "room_portals" not in TrainConfig(memory_rooms=True).to_dict()  # stored models' records stay as written


def test_recorded_form_is_unchanged_and_reads_back():
    assert config_hash(TrainConfig().to_dict()) == PINNED_DEFAULT
    tuned = TrainConfig.fine_tune(init_from="shipped", memory_map=True)
    assert config_hash(tuned.to_dict()) == PINNED_FINE_TUNE
    # a resumed run rebuilds its config from the recorded one, lists and all
    assert TrainConfig(**tuned.to_dict()).to_dict() == tuned.to_dict()
    assert dataclasses.replace(tuned, steps=3072).steps == 3072
    with pytest.raises(AsiDesignError, match=r"^train: steps "):
        dataclasses.replace(tuned, steps=-1)
