"""``TrainConfig``: every knob of a training run, kept apart from the training loop.

The command line reads its defaults to describe ``asi-design train`` without loading torch or
stable-baselines3; :mod:`asi_design.policy.train` runs it. The study's Table 1 maps onto SB3 as
``docs/shooter.md`` says: ``n_envs=320, n_steps=64`` (time horizon 64, buffer 20480),
``batch_size=2048``, ``n_epochs=3``, learning rate 3e-4 linear to 0, clip 0.2 linear to 0.1,
entropy 0.01 linear to 0, gamma 0.99, lambda 0.95, two hidden layers of 128.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from asi_design.core.defaults import ADAPT_STEPS_RANGE, CELL
from asi_design.core.errors import AsiDesignError
from asi_design.policy.memory import MemoryMap
from asi_design.world.generate import GeneratorConfig

__all__ = ["TrainConfig", "AdaptConfig", "CURRICULA"]

# The layouts a shooter trains on: shares of generator settings, in order over the layout seeds.
# "office" is the generator's own range (double-loaded corridors, 420-2,600 m2); "mixed" adds the
# floors real buildings have that it rarely makes: large floors with long corridors and many
# similar rooms (1,600-5,000 m2, up to 400 people), open-plan halls (rooms 10-22 m wide and
# 8-14 m deep: libraries, open offices, classrooms) and sparse occupancy (40-90 m2 a person).
CURRICULA: dict[str, tuple[tuple[float, GeneratorConfig], ...]] = {
    "office": ((1.0, GeneratorConfig()),),
    "mixed": (
        (0.5, GeneratorConfig()),
        (0.2, GeneratorConfig(bar_length=(80.0, 160.0), room_depth=(6.0, 9.0), corridor_width=(2.0, 3.5),
                              m2_per_occupant=(14.0, 60.0), occupants=(20, 400))),
        (0.15, GeneratorConfig(room_width=(10.0, 22.0), room_depth=(8.0, 14.0), m2_per_occupant=(10.0, 40.0))),
        (0.15, GeneratorConfig(m2_per_occupant=(40.0, 90.0))),
    ),
}


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """Every knob of a training run; recorded in the model's metadata."""

    steps: int = 5_000_000
    n_envs: int = 320
    n_steps: int = 64
    batch_size: int = 2048
    n_epochs: int = 3
    learning_rate: float = 3e-4
    learning_rate_final: float = 0.0
    clip_range: float = 0.2
    clip_range_final: float = 0.1
    ent_coef: float = 0.01
    ent_coef_final: float = 0.0
    gamma: float = 0.99
    gae_lambda: float = 0.95
    hidden: tuple[int, ...] = (128, 128)
    layouts: int = 200
    layout_seed: int = 0
    occupants_range: tuple[int, int] = (30, 120)
    preset: str = "default"  # the rules of harm and movement
    episode: str = "incident"  # "incident": the preset's own incident; "study": the study's episode rules on top
    frame_stack: int = 1  # observations the policy sees: the last k frames, newest last
    curriculum: str = "mixed"  # which layouts (CURRICULA)
    memory_map: bool = False  # observations end with the shooter's visit memory (asi_design.policy.memory)
    memory_sight: bool = False  # ... and with where it last saw an occupant (MemoryMap.sight)
    init_from: str | None = None  # start from this trained model ("shipped": the shipped one; asi_design.policy.warm_start)
    init_warmup: int | None = None  # steps per env it plays first to scale the inputs it lacked (None: one incident)
    cell: float = CELL
    seed: int = 0
    summary_every: int = 50_000
    checkpoint_every: int = 500_000
    keep_checkpoints: int = 100
    torch_threads: int = 2

    def __post_init__(self) -> None:
        for name in ("steps", "n_envs", "n_steps", "batch_size", "n_epochs", "layouts", "summary_every", "checkpoint_every"):
            if int(getattr(self, name)) < 1:
                raise AsiDesignError(f"train: {name} must be >= 1, got {getattr(self, name)}")
        if self.episode not in ("study", "incident"):
            raise AsiDesignError(f"train: episode must be 'study' or 'incident', got {self.episode!r}")
        if self.curriculum not in CURRICULA:
            raise AsiDesignError(f"train: unknown curriculum {self.curriculum!r} (known: {', '.join(CURRICULA)})")
        if (self.memory_map or self.memory_sight) and int(self.frame_stack) > 1:
            raise AsiDesignError("train: a memory (visit map or sight) and a frame stack together are not supported; choose one")
        if int(self.frame_stack) < 1:
            raise AsiDesignError(f"train: frame_stack must be >= 1, got {self.frame_stack}")
        if (self.n_envs * self.n_steps) % self.batch_size:
            raise AsiDesignError(f"train: n_envs * n_steps ({self.n_envs * self.n_steps}) must be a multiple of batch_size ({self.batch_size})")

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
        if not (self.memory_map or self.memory_sight):
            return None
        return MemoryMap(visits=self.memory_map, sight=self.memory_sight)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["hidden"] = list(self.hidden)
        d["occupants_range"] = list(self.occupants_range)
        return d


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
            raise AsiDesignError(f"--adapt: expected {lo:,} to {hi:,} training steps, got {self.steps:,}")
        if not 0 <= self.critic_warmup < 1:
            raise AsiDesignError(f"adapt: critic_warmup must be in [0, 1), got {self.critic_warmup}")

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
        return dataclasses.asdict(self) | {"rollout_envs": self.rollout_envs, "batch_size": self.batch_size,
                                           "trained_steps": self.trained_steps}
