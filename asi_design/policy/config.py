"""``TrainConfig``: every knob of a training run, kept apart from the training loop.

The command line reads its defaults to describe ``asi-design train`` without loading torch or
stable-baselines3; :mod:`asi_design.policy.train` runs it. The study's Table 1 maps onto SB3 as
``docs/shooter.md`` says: ``n_envs=320, n_steps=64`` (time horizon 64, buffer 20480),
``batch_size=2048``, ``n_epochs=3``, learning rate 3e-4 linear to 0, clip 0.2 linear to 0.1,
entropy 0.01 linear to 0, gamma 0.99, lambda 0.95, two hidden layers of 128.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from asi_design.core.defaults import ADAPT_STEPS_RANGE, CELL, CELL_RANGE
from asi_design.core.errors import ConfigError
from asi_design.core.fields import check_fields, choice, flag, number, text, whole
from asi_design.policy.memory import MemoryMap
from asi_design.world.generate import GeneratorConfig
from asi_design.world.generate_building import BuildingConfig

__all__ = ["CURRICULA", "AdaptConfig", "TrainConfig"]

# The layouts a shooter trains on: shares of generator settings, in order over the layout seeds.
# "office" is the generator's own range (double-loaded corridors, 420-2,600 m2); "mixed" adds the
# floors real buildings have that it rarely makes: large floors with long corridors and many
# similar rooms (1,600-5,000 m2, up to 400 people), open-plan halls (rooms 10-22 m wide and
# 8-14 m deep: libraries, open offices, classrooms) and sparse occupancy (40-90 m2 a person).
# "halls" leans toward the plans a corridor-and-rooms floor least resembles (the hand-drawn
# library and courtyard school): more open-plan halls, and courtyard, U and L floors of wide
# rooms. "buildings" is the building generator's offices and schools of 2-4 storeys and 1-2
# stairs (seeds below its held-out 100,000), for a shooter learning the stairs. "storeys" is
# "mixed" at four fifths of the layouts and "buildings" at the last fifth, so one run keeps a
# shooter's one-storey play and its stairs (a run on either alone loses the other). "furnished"
# is "storeys" with 1-4 long see-through counters and table rows in each one-storey plan (the
# lobby's first): people a shooter sees over furniture it must walk around to reach.
_LARGE = GeneratorConfig(
    bar_length=(80.0, 160.0),
    room_depth=(6.0, 9.0),
    corridor_width=(2.0, 3.5),
    m2_per_occupant=(14.0, 60.0),
    occupants=(20, 400),
)
_HALLS = GeneratorConfig(room_width=(10.0, 22.0), room_depth=(8.0, 14.0), m2_per_occupant=(10.0, 40.0))
_SPARSE = GeneratorConfig(m2_per_occupant=(40.0, 90.0))
_COUNTERS = (1, 4)
CURRICULA: dict[str, tuple[tuple[float, GeneratorConfig | BuildingConfig], ...]] = {
    "office": ((1.0, GeneratorConfig()),),
    "mixed": (
        (0.5, GeneratorConfig()),
        (0.2, _LARGE),
        (0.15, _HALLS),
        (0.15, _SPARSE),
    ),
    "halls": (
        (0.35, GeneratorConfig()),
        (0.15, _LARGE),
        (0.25, _HALLS),
        (
            0.15,
            GeneratorConfig(
                shapes=("courtyard", "U", "L"),
                room_width=(8.0, 16.0),
                room_depth=(7.0, 12.0),
                m2_per_occupant=(12.0, 40.0),
            ),
        ),
        (0.1, _SPARSE),
    ),
    "buildings": ((0.5, BuildingConfig(kind="office")), (0.5, BuildingConfig(kind="school"))),
    "storeys": (
        (0.4, GeneratorConfig()),
        (0.16, _LARGE),
        (0.12, _HALLS),
        (0.12, _SPARSE),
        (0.1, BuildingConfig(kind="office")),
        (0.1, BuildingConfig(kind="school")),
    ),
    "furnished": (
        (0.4, GeneratorConfig(counters=_COUNTERS)),
        (0.16, dataclasses.replace(_LARGE, counters=_COUNTERS)),
        (0.12, dataclasses.replace(_HALLS, counters=_COUNTERS)),
        (0.12, dataclasses.replace(_SPARSE, counters=_COUNTERS)),
        (0.1, BuildingConfig(kind="office")),
        (0.1, BuildingConfig(kind="school")),
    ),
}


def _presets() -> tuple[str, ...]:
    from asi_design.sim.config import PRESETS

    return tuple(PRESETS)


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """Every knob of a training run; recorded in the model's metadata.

    Each field's range is its metadata (:mod:`asi_design.core.fields`), checked on creation with
    one line naming the field (:class:`~asi_design.core.errors.ConfigError`, exit code 2, ``train: ...``);
    the rules that tie fields together (a batch divides a rollout, a memory or a frame stack)
    follow. :func:`~asi_design.core.fields.specs` lists the ranges for help and documents.

    >>> TrainConfig(gamma=1.5)
    Traceback (most recent call last):
    ...
    asi_design.core.errors.ConfigError: train: gamma must be a number within [0, 1], got 1.5
    """

    steps: int = field(default=5_000_000, metadata=whole(ge=1, unit="steps", doc="environment steps in all"))
    n_envs: int = field(default=320, metadata=whole(ge=1, doc="environments stepped together"))
    n_steps: int = field(default=64, metadata=whole(ge=1, unit="steps", doc="steps per environment per rollout"))
    batch_size: int = field(default=2048, metadata=whole(ge=1, doc="minibatch size; divides n_envs * n_steps"))
    n_epochs: int = field(default=3, metadata=whole(ge=1, doc="passes over each rollout"))
    learning_rate: float = field(default=3e-4, metadata=number(gt=0, doc="starting learning rate"))
    learning_rate_final: float = field(default=0.0, metadata=number(ge=0, doc="learning rate at the end (linear)"))
    clip_range: float = field(default=0.2, metadata=number(gt=0, doc="starting PPO clip range"))
    clip_range_final: float = field(default=0.1, metadata=number(ge=0, doc="clip range at the end (linear)"))
    ent_coef: float = field(default=0.01, metadata=number(ge=0, doc="starting entropy coefficient"))
    ent_coef_final: float = field(default=0.0, metadata=number(ge=0, doc="entropy coefficient at the end (linear)"))
    gamma: float = field(default=0.99, metadata=number(ge=0, le=1, doc="discount factor"))
    gae_lambda: float = field(default=0.95, metadata=number(ge=0, le=1, doc="GAE lambda"))
    hidden: tuple[int, ...] = field(
        default=(128, 128), metadata=whole(ge=1, items="list", doc="units of each hidden layer")
    )
    layouts: int = field(default=200, metadata=whole(ge=1, doc="generated training layouts"))
    layout_seed: int = field(default=0, metadata=whole(ge=0, doc="seed of the first training layout"))
    occupants_range: tuple[int, int] = field(
        default=(30, 120), metadata=whole(ge=0, items="pair", unit="people", doc="occupants per episode, drawn")
    )
    preset: str = field(default="default", metadata=choice(_presets, doc="the rules of harm and movement"))
    episode: str = field(
        default="incident",
        metadata=choice(
            ("incident", "study"),
            doc="'incident': the preset's own incident; 'study': the study's episode rules on top",
        ),
    )
    frame_stack: int = field(
        default=1, metadata=whole(ge=1, doc="observations the policy sees: the last k frames, newest last")
    )
    curriculum: str = field(default="mixed", metadata=choice(lambda: tuple(CURRICULA), doc="which layouts (CURRICULA)"))
    memory_map: bool = field(
        default=False, metadata=flag(doc="observations end with the shooter's visit memory (asi_design.policy.memory)")
    )
    memory_sight: bool = field(
        default=False, metadata=flag(doc="... and with where it last saw an occupant (MemoryMap.sight)")
    )
    memory_stairs: bool = field(
        default=False,
        metadata=flag(doc="... and with the nearest way up and down a storey (MemoryMap.stairs)"),
    )
    memory_rooms: bool = field(
        default=False,
        metadata=flag(doc="... and with the rooms where most people sat, not yet entered (MemoryMap.rooms)"),
    )
    room_portals: bool = field(
        default=False,
        metadata=flag(doc="... the rooms' directions aimed along the walk's openings (MemoryMap.room_portals)"),
    )
    sight_walk: bool = field(
        default=False,
        metadata=flag(doc="... the sighting's direction aimed along the walk round furniture (MemoryMap.sight_walk)"),
    )
    ray_walk: bool = field(
        default=False,
        metadata=flag(
            doc="... the rays read as the furniture in front of people it cannot walk to (MemoryMap.ray_walk)"
        ),
    )
    furniture_rays: bool = field(
        default=False,
        metadata=flag(doc="... every ray read as the furniture in its way (MemoryMap.furniture_rays)"),
    )
    tune: str = field(
        default="all",
        metadata=choice(
            ("all", "new-inputs"),
            doc="with init_from: train every weight, or only those that read the inputs the model lacked",
        ),
    )
    init_from: str | None = field(
        default=None,
        metadata=text(
            optional=True,
            null="from scratch",
            doc="start from this trained model ('shipped': the shipped one; asi_design.policy.warm_start)",
        ),
    )
    init_warmup: int | None = field(
        default=None,
        metadata=whole(
            ge=0,
            optional=True,
            null="one incident",
            unit="steps",
            doc="steps per env it plays first to scale the inputs it lacked",
        ),
    )
    cell: float = field(
        default=CELL,
        metadata=number(ge=CELL_RANGE[0], le=CELL_RANGE[1], unit="m", doc="grid cell of the training layouts"),
    )
    seed: int = field(default=0, metadata=whole(ge=0, doc="seed of the environments and the policy"))
    summary_every: int = field(default=50_000, metadata=whole(ge=1, unit="steps", doc="progress line interval"))
    checkpoint_every: int = field(default=500_000, metadata=whole(ge=1, unit="steps", doc="checkpoint interval"))
    keep_checkpoints: int = field(default=100, metadata=whole(ge=1, doc="newest checkpoints kept"))
    torch_threads: int = field(default=2, metadata=whole(ge=1, doc="torch's threads"))

    def __post_init__(self) -> None:
        check_fields(self, error=ConfigError, prefix="train")
        if self.tune != "all" and self.init_from is None:
            raise ConfigError("train: --tune new-inputs needs --init-from (the model whose weights stay)")
        if self.room_portals and not self.memory_rooms:
            raise ConfigError("train: --room-portals aims the room values: it needs --memory-rooms")
        if self.sight_walk and not self.memory_sight:
            raise ConfigError("train: --sight-walk aims the sighting's direction: it needs --memory-sight")
        if self.ray_walk and not self.memory_sight:
            raise ConfigError("train: --ray-walk reads the rays beside the sighting: it needs --memory-sight")
        if self.furniture_rays and not self.memory_sight:
            raise ConfigError("train: --furniture-rays reads the rays beside the sighting: it needs --memory-sight")
        if self.memory() is not None and self.frame_stack > 1:
            raise ConfigError(
                "train: a memory (visit map or sight) and a frame stack together are not supported; choose one"
            )
        if (self.n_envs * self.n_steps) % self.batch_size:
            raise ConfigError(
                f"train: n_envs * n_steps ({self.n_envs * self.n_steps}) must be a multiple of batch_size ({self.batch_size})"
            )

    @classmethod
    def fine_tune(cls, **options: Any) -> TrainConfig:
        """A run that starts from a trained model (``init_from``): schedules for going on, not starting.

        The model it starts from ended its own schedules at clip 0.1 and no entropy bonus;
        starting the entropy bonus again at 0.01 would undo part of what it learned before a new
        memory is of any use. So, unless ``options`` say otherwise: clip 0.1 throughout, entropy
        0.001 linear to 0, and the from-scratch learning rate (3e-4 linear to 0), which the weights
        reading a new memory need to grow from zero: at 1e-4 they stayed small and the model
        gained half as much (docs/shooter.md, candidates G-I).
        """
        tuned = {"clip_range": 0.1, "clip_range_final": 0.1, "ent_coef": 0.001}
        return cls(**(tuned | options))

    def memory(self) -> MemoryMap | None:
        """The memory the policy's observations end with, or None."""
        if not (self.memory_map or self.memory_sight or self.memory_stairs or self.memory_rooms):
            return None
        return MemoryMap(
            visits=self.memory_map,
            sight=self.memory_sight,
            stairs=self.memory_stairs,
            rooms=self.memory_rooms,
            room_portals=self.room_portals,
            sight_walk=self.sight_walk,
            ray_walk=self.ray_walk,
            furniture_rays=self.furniture_rays,
        )

    def to_dict(self) -> dict[str, Any]:
        """The fields; those added with the stairs are left out at their defaults, as models before them recorded it."""
        d = dataclasses.asdict(self)
        for name in _LATER_FIELDS:
            if d[name] == _DEFAULTS[name]:
                del d[name]
        d["hidden"] = list(self.hidden)
        d["occupants_range"] = list(self.occupants_range)
        return d


_LATER_FIELDS = (
    "memory_stairs",
    "memory_rooms",
    "room_portals",
    "sight_walk",
    "ray_walk",
    "furniture_rays",
    "tune",
)  # omitted from to_dict at their defaults (stored hashes stay)
_DEFAULTS = {f.name: f.default for f in dataclasses.fields(TrainConfig)}


@dataclass(frozen=True, kw_only=True)
class AdaptConfig:
    """How ``--adapt STEPS`` fine-tunes a model on one site (:mod:`asi_design.policy.adapt`).

    The shipped model ended its schedule with learning rate and entropy at 0, so fine-tuning
    starts gently (a third of the from-scratch rate, linear to 0, clip 0.1, no entropy bonus)
    to sharpen the policy on the site rather than relearn it. A model without a trained critic
    (the models shipped before the 40 M-step one kept their actor only) first trains the critic alone for
    ``critic_warmup`` of the steps: advantages from a random critic would push the actor
    anywhere. Rollouts shrink with the budget (``rollout_envs``), so a small budget still gets
    several updates.
    """

    steps: int
    seed: int = 0
    n_envs: int = 64
    n_steps: int = 64
    minibatches: int = 4
    n_epochs: int = 3
    learning_rate: float = 1e-4
    clip_range: float = 0.1
    ent_coef: float = 0.0
    gamma: float = 0.99
    gae_lambda: float = 0.95
    critic_warmup: float = 0.25
    min_updates: int = 8
    torch_threads: int = 1  # one thread: the same floats on any machine, and the simulator keeps the cores

    def __post_init__(self) -> None:
        lo, hi = ADAPT_STEPS_RANGE
        if not lo <= int(self.steps) <= hi:
            raise ConfigError(f"--adapt: expected {lo:,} to {hi:,} training steps, got {self.steps:,}")
        if not 0 <= self.critic_warmup < 1:
            raise ConfigError(f"adapt: critic_warmup must be in [0, 1), got {self.critic_warmup}")

    @property
    def rollout_envs(self) -> int:
        """Environments per rollout: ``n_envs``, fewer when the budget would give under ``min_updates`` updates."""
        return max(1, min(self.n_envs, int(self.steps) // (self.n_steps * self.min_updates)))

    @property
    def batch_size(self) -> int:
        return max(1, self.rollout_envs * self.n_steps // self.minibatches)

    @property
    def trained_steps(self) -> int:
        """Steps actually taken: SB3 collects whole rollouts, so ``steps`` rounded up to one."""
        roll = self.rollout_envs * self.n_steps
        return -(-int(self.steps) // roll) * roll

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self) | {
            "rollout_envs": self.rollout_envs,
            "batch_size": self.batch_size,
            "trained_steps": self.trained_steps,
        }
