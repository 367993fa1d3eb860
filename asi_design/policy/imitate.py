"""``asi-design imitate``: a learned shooter's actor taught by a scripted one (behaviour cloning, DAgger).

The ``insider`` (:mod:`asi_design.shooters.insider`) plans a sweep over the rooms on the
building graph; the PPO shooter, given the same knowledge as inputs (the room values of
:mod:`asi_design.policy.room_memory`), found on its own a different way to use it, strong on
corridor plans and weak on halls (docs/shooter.md). Imitation shows it the insider's way: the
teacher plays the training layouts, and at every step the student's network input (its sensor,
memory and room values, exactly what it reads when it plays) is kept with the teacher's action;
the actor is then fitted to those actions by cross-entropy. A policy fitted to the teacher's own
episodes drifts off them where it errs, into states the teacher never showed it, so every round
after the first lets the fitted student drive most steps while the teacher still labels each one
(DAgger, Ross, Gordon and Bagnell 2011), and each fit uses every round's data so far.

The fit starts from the base model's actor (its weights and normaliser), and the critic is kept
as it was, so the result is a whole PPO policy that ``asi-design train --init-from`` goes on
training with PPO: imitation gives the start, reinforcement the rest. On its own an imitated
actor plays worse than the teacher (the teacher acts on a plan and a path it keeps, which the
student's one-step input shows only in part: about 65-70 % of its actions agree).

Everything is seeded: the teacher draws no numbers, the student samples from its per-episode
stream (that of the PPO shooter), the mixing draws from ``seed + round``, torch runs on one
thread from ``torch.manual_seed(seed)``; the same command writes the same weights.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.core.errors import ConfigError, ModelError
from asi_design.core.fields import check_fields, number, whole
from asi_design.core.streams import episode_keys, stream_salt
from asi_design.policy.actor import PPO_STREAM, CompiledActor
from asi_design.policy.memory import VisitMemory
from asi_design.policy.model import (
    ShooterModel,
    actor_state_from_sb3,
    input_layout,
    load_model,
    model_paths,
    save_retrained,
)
from asi_design.sim import run_episodes

__all__ = ["Demonstrations", "ImitateConfig", "collect", "fit", "imitate"]


@dataclass(frozen=True, kw_only=True)
class ImitateConfig:
    """How the actor is taught (see the module docstring).

    ``epochs`` has one entry per round: round ``k`` collects ``runs`` episodes (the teacher
    drives every step in round 0, a share ``teacher_share`` of the steps after it), then fits
    the base model's actor for ``epochs[k]`` passes over all the data so far.
    """

    epochs: tuple[int, ...] = (4, 6)
    runs: int = field(default=960, metadata=whole(ge=1, le=100_000, doc="episodes per round"))
    teacher_share: float = field(
        default=0.3, metadata=number(ge=0.0, le=1.0, doc="share of steps the teacher drives after the first round")
    )
    learning_rate: float = field(default=1e-3, metadata=number(gt=0.0, le=1.0, doc="Adam's, linear to 0"))
    batch_size: int = field(default=4096, metadata=whole(ge=1, le=1_000_000, doc="samples per gradient step"))
    n_envs: int = field(default=320, metadata=whole(ge=1, le=10_000, doc="episodes played side by side"))
    seed: int = field(default=0, metadata=whole(ge=0, doc="round k's episodes and mixing draw from seed + k"))

    def __post_init__(self) -> None:
        check_fields(self, error=ConfigError, prefix="imitate")
        if not self.epochs or any(int(e) < 1 or int(e) > 1000 for e in self.epochs):
            raise ConfigError(f"imitate: epochs needs one count of 1-1000 per round, got {list(self.epochs)}")

    @property
    def rounds(self) -> int:
        return len(self.epochs)

    def to_dict(self) -> dict[str, Any]:
        return {
            "epochs": [int(e) for e in self.epochs],
            "runs": self.runs,
            "teacher_share": self.teacher_share,
            "learning_rate": self.learning_rate,
            "batch_size": self.batch_size,
            "n_envs": self.n_envs,
            "seed": self.seed,
        }


@dataclass(frozen=True)
class Demonstrations:
    """One round's steps: the student's inputs (float32 ``(n, obs_dim)``) and the teacher's actions (int8 ``(n,)``)."""

    inputs: np.ndarray
    actions: np.ndarray
    harm_rate: float  # mean over the round's episodes, as the mixed driver played them
    episodes: int


class _Student:
    """The model's network input for every env (observation, memory), and its sampled actions."""

    def __init__(self, model: ShooterModel):
        layout = input_layout(model)
        if layout.frames != 1:
            raise ModelError(f"imitate takes a model of one frame (this one stacks {layout.frames})")
        self.model = model
        self.spec = layout.memory
        self.actor = CompiledActor(model)
        self.salt = stream_salt(PPO_STREAM)
        self._memory: VisitMemory | None = None

    def inputs(self, obs: np.ndarray, state: Any) -> np.ndarray:
        if self.spec is None:
            return np.asarray(obs, np.float32)
        if self._memory is None or self._memory.n_envs != len(obs):
            self._memory = VisitMemory(self.spec, len(obs))
        return self._memory.inputs(obs, state.world, state.episode_step)

    def act(self, x: np.ndarray, state: Any) -> np.ndarray:
        keys, steps = episode_keys(state, len(x))
        return self.actor.act(x, keys, steps, self.salt)


class _Recorder:
    """A shooter for ``run_episodes``: keeps each live env's input and the teacher's action, lets one of them drive."""

    def __init__(self, student: _Student, teacher: Any, teacher_share: float, seed: int):
        self.student, self.teacher, self.share = student, teacher, float(teacher_share)
        self.rng = np.random.default_rng(seed)
        self.inputs: list[np.ndarray] = []
        self.actions: list[np.ndarray] = []

    def reset(self, n_envs: int) -> None:
        if hasattr(self.teacher, "reset"):
            self.teacher.reset(n_envs)

    def act(self, obs: np.ndarray, state: Any) -> np.ndarray:
        x = self.student.inputs(obs, state)
        taught = np.asarray(self.teacher.act(obs, state), np.int64)
        alive = np.asarray(state.world.alive).astype(bool)
        self.inputs.append(x[alive].astype(np.float32))
        self.actions.append(taught[alive].astype(np.int8))
        if self.share >= 1.0:
            return taught
        own = self.student.act(x, state)
        return np.where(self.rng.random(len(x)) < self.share, taught, own)


def collect(
    student: ShooterModel,
    teacher: Any,
    worlds: Sequence,
    config,
    *,
    runs: int,
    seed: int,
    teacher_share: float = 1.0,
    n_envs: int = 320,
    progress: Callable[[float], None] | None = None,
) -> Demonstrations:
    """Play ``runs`` episodes on ``worlds``, the teacher driving a share ``teacher_share`` of the steps.

    Args:
        student: the model whose inputs are kept (and who drives the other steps).
        teacher: a shooter (``act(obs, state)``), e.g. ``get_shooter("insider")``.
        config: the :class:`~asi_design.sim.SimConfig` of the episodes (training's).
    """
    rec = _Recorder(_Student(student), teacher, teacher_share, seed)
    records = run_episodes(list(worlds), rec, n_runs=runs, seed=seed, config=config, n_envs=n_envs, progress=progress)
    return Demonstrations(
        inputs=np.concatenate(rec.inputs),
        actions=np.concatenate(rec.actions),
        harm_rate=float(np.mean([r.harm_rate for r in records])),
        episodes=len(records),
    )


def fit(
    base: ShooterModel,
    full_policy: dict[str, np.ndarray],
    data: Sequence[Demonstrations],
    *,
    epochs: int,
    learning_rate: float,
    batch_size: int,
    seed: int,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The base's actor fitted to the teacher's actions in ``data``; returns the new full policy and the fit's figures.

    A twentieth of the samples (drawn with the seed) is held back to measure the fit: its loss
    (cross-entropy, nats) and agreement (the share where the student's most likely action is
    the teacher's), before and after.
    """
    import torch  # training only: collecting and the rest of the package run without it
    from torch import nn

    from asi_design.policy.torch_model import actor

    torch.set_num_threads(1)
    torch.manual_seed(seed)
    x = np.concatenate([d.inputs for d in data])
    y = np.concatenate([d.actions for d in data]).astype(np.int64)
    if len(x) < 40:
        raise ConfigError(f"imitate: {len(x):,} steps are too few to fit to (at least 40)")
    xn, yt = torch.from_numpy(base.normalise(x)), torch.from_numpy(y)
    hidden = [int(h) for h in base.meta["hidden"]]
    net = actor(base.obs_dim, hidden, base.n_actions)
    names = _actor_names(len(hidden))
    net.load_state_dict(
        {
            f"{i}.{p}": torch.from_numpy(np.asarray(full_policy[f"{k}.{p}"]))
            for i, k in names
            for p in ("weight", "bias")
        }
    )
    n = len(xn)
    perm = torch.randperm(n)
    val, train = perm[: n // 20], perm[n // 20 :]
    opt = torch.optim.Adam(net.parameters(), lr=learning_rate)
    loss_fn = nn.CrossEntropyLoss()
    batch_size = min(batch_size, len(train))  # a smoke-test round has fewer steps than one batch
    total = epochs * (len(train) // batch_size)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: 1 - s / total)

    def measure() -> tuple[float, float]:
        with torch.no_grad():
            logits = net(xn[val])
            return float(loss_fn(logits, yt[val])), float((logits.argmax(1) == yt[val]).float().mean())

    before = measure()
    t0 = time.perf_counter()
    for epoch in range(epochs):
        order = train[torch.randperm(len(train))]
        for i in range(0, len(order) - batch_size + 1, batch_size):
            b = order[i : i + batch_size]
            loss = loss_fn(net(xn[b]), yt[b])
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
        if progress is not None:
            progress(epoch + 1, epochs)
    after = measure()
    state = net.state_dict()
    out = dict(full_policy)
    for index, key in names:
        for part in ("weight", "bias"):
            out[f"{key}.{part}"] = state[f"{index}.{part}"].detach().numpy().copy()
    return out, {
        "samples": int(n),
        "held_back": int(len(val)),
        "batch_size": int(batch_size),
        "loss_before": round(before[0], 4),
        "agreement_before": round(before[1], 4),
        "loss": round(after[0], 4),
        "agreement": round(after[1], 4),
        "fit_s": round(time.perf_counter() - t0, 1),
    }


def _actor_names(n_hidden: int) -> list[tuple[str, str]]:
    """``(torch Sequential index, SB3 policy key)`` of each actor layer."""
    return [(str(2 * k), f"mlp_extractor.policy_net.{2 * k}") for k in range(n_hidden)] + [
        (str(2 * n_hidden), "action_net")
    ]


def imitate(
    base: str | Path | None,
    teacher: Any,
    worlds: Sequence,
    sim_config,
    cfg: ImitateConfig,
    out: str | Path,
    *,
    record: dict[str, Any],
    progress: Callable[[str, float, float], None] | None = None,
) -> tuple[Path, list[dict[str, Any]]]:
    """Teach the actor of the model at ``base`` (None: the shipped one) ``cfg.rounds`` rounds; write ``out``/shooter.*.

    Args:
        teacher: the shooter whose actions are copied.
        worlds, sim_config: the episodes' layouts and rules (training's: ``training_worlds``,
            ``training_sim_config``).
        record: what the model's metadata says of the run (``command``, teacher, layouts); the
            rounds' figures and the base's weights hash are added under ``imitation``.
        progress: called with (what, done, total) as episodes and epochs finish.

    Returns:
        The ``.pt`` path written and each round's figures.

    Raises:
        ModelError: the base is missing, stacks frames, or kept no full policy (no critic to go on with).
    """
    from asi_design.policy.adapted import weights_sha256
    from asi_design.policy.export import load_policy_state  # imports stable-baselines3: only when teaching

    model = load_model(base)
    name = str(base) if base is not None else "shipped model"
    full = load_policy_state(base)
    if full is None:
        raise ModelError(f"{name}: the model kept no full policy (shooter.policy.npz), so no critic to go on with")
    full = {k: np.asarray(v) for k, v in full.items()}
    hidden = [int(h) for h in model.meta["hidden"]]
    student, data, rounds = model, [], []
    policy = full
    for k, epochs in enumerate(cfg.epochs):
        share = 1.0 if k == 0 else cfg.teacher_share
        label = f"round {k + 1}/{cfg.rounds}"
        demos = collect(
            student,
            teacher,
            worlds,
            sim_config,
            runs=cfg.runs,
            seed=cfg.seed + k,
            teacher_share=share,
            n_envs=cfg.n_envs,
            progress=None
            if progress is None
            else (lambda done, lab=label: progress(f"{lab}: episodes", done, cfg.runs)),
        )
        data.append(demos)
        policy, figures = fit(
            model,
            full,
            data,
            epochs=int(epochs),
            learning_rate=cfg.learning_rate,
            batch_size=cfg.batch_size,
            seed=cfg.seed,
            progress=None if progress is None else (lambda e, n, lab=label: progress(f"{lab}: fit", e, n)),
        )
        actor = actor_state_from_sb3(policy, hidden)
        student = ShooterModel(
            layers=tuple(
                (np.asarray(actor[f"{2 * j}.weight"], np.float32), np.asarray(actor[f"{2 * j}.bias"], np.float32))
                for j in range(len(hidden) + 1)
            ),
            obs_mean=model.obs_mean,
            obs_var=model.obs_var,
            clip_obs=model.clip_obs,
            epsilon=model.epsilon,
            meta=model.meta,
        )
        rounds.append(
            {
                "round": k + 1,
                "seed": cfg.seed + k,
                "teacher_share": share,
                "episodes": demos.episodes,
                "steps": int(len(demos.actions)),
                "harm_rate": round(demos.harm_rate, 4),
                "epochs": int(epochs),
                **figures,
            }
        )
    meta = json.loads(model_paths(base)[2].read_text())
    for key in ("obs_mean", "obs_var", "clip_obs", "epsilon", "format", "sb3_policy", "obs_count"):
        meta.pop(key, None)
    meta["command"] = record.get("command", meta.get("command"))
    meta["imitation"] = {
        **record,
        "base": {"model": name, "command": model.meta.get("command"), "weights_sha256": weights_sha256(base)},
        "config": cfg.to_dict(),
        "rounds": rounds,
    }
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = save_retrained(model, out / "shooter.pt", policy=policy, meta=meta)
    return path, rounds
