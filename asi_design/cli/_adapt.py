"""``--adapt STEPS`` on evaluate, compare, batch and study: a site-aware attacker before the runs.

:func:`prepare` is what those commands call between building their batch and running it: with
``--adapt`` it fine-tunes the learned shooter on the batch's own worlds and rules
(:mod:`asi_design.policy.adapt`), keeps it in ``<out>/ppo-adapted/``, and points the runs at it;
with ``--shooters`` it also lets ``ppo-adapted`` play beside the others (added when not listed),
so the envelope shows the shipped and the adapted model side by side. A rerun in the same folder
reuses the adapted model when it was made with the same settings, refuses when not (``--restart``
trains it again, as it restarts the runs).
"""

from __future__ import annotations

import argparse
import dataclasses
import re
from pathlib import Path
from typing import Any

from asi_design.cli._common import capped, command_line, say
from asi_design.core.defaults import ADAPT_STEPS_RANGE
from asi_design.core.errors import ConfigError
from asi_design.policy.adapted import ADAPTED_NAME, read_adaptation, reusable, settings_changes
from asi_design.policy.config import AdaptConfig
from asi_design.runs.envelope import is_learned, shooter_label, with_shooters
from asi_design.runs.variant import Batch
from asi_design.shooters.registry import check_shooter
from asi_design.world.build import build_world

__all__ = ["adapt_steps", "adapted_result", "add_adapt_argument", "prepare"]

_SUFFIX = {"": 1, "k": 1_000, "m": 1_000_000}
_REPORTED = (
    "name",
    "model",
    "base",
    "base_fingerprint",
    "steps",
    "trained_steps",
    "seed",
    "training_seed",
    "critic",
    "critic_warmup_steps",
    "train_wall_s",
    "steps_per_s",
    "harm_rate_first",
    "harm_rate_last",
    "reward_per_step_first",
    "reward_per_step_last",
    "weights_sha256",
    "worlds",
    "settings_hash",
    "created",
)


def add_adapt_argument(group) -> None:
    group.add_argument(
        "--adapt",
        type=adapt_steps,
        default=None,
        metavar="STEPS",
        help="before the runs, fine-tune the learned shooter (the shipped ppo, or --shooter MODEL_DIR) "
        "with PPO on this plan and its variants for STEPS environment steps (e.g. 200k), keep it "
        f"in OUT/{ADAPTED_NAME}/ and run with it; with --shooters, {ADAPTED_NAME} plays beside "
        "the others. A rerun in the same folder reuses it (see docs/shooter.md)",
    )


def adapt_steps(text: str) -> int:
    """``--adapt``: a whole number of steps, with an optional ``k`` or ``M`` (``200k``, ``1.5M``)."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kKmM]?)\s*", str(text))
    if m is None:
        raise argparse.ArgumentTypeError(f"expected a number of training steps such as 200000 or 200k, got {text!r}")
    value = float(m.group(1)) * _SUFFIX[m.group(2).lower()]
    lo, hi = ADAPT_STEPS_RANGE
    if value != int(value) or not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"expected {lo:,} to {hi:,} training steps, got {text}")
    return int(value)


def _base(batch: Batch, args: argparse.Namespace, shooters: list[str]) -> str:
    """The model to fine-tune: ``--shooter`` when it is learned, else the shipped one (for ``--shooters``)."""
    spec = getattr(args, "shooter", "ppo")
    if is_learned(spec, check_shooter(spec)):
        if any(v.shooter == spec for v in batch.variants) or ADAPTED_NAME in shooters:
            return spec
        raise ConfigError(f"--adapt: no variant plays --shooter {spec} (the batch file names other shooters)")
    if ADAPTED_NAME in shooters:
        return "ppo"
    raise ConfigError(
        f"--adapt fine-tunes a learned shooter, and --shooter {spec} is scripted: use --shooter ppo "
        f"(or a model folder), or list {ADAPTED_NAME} in --shooters"
    )


def _site(batch: Batch) -> tuple[list, list[dict[str, Any]]]:
    """The distinct worlds of the batch's variants (plan, blocked exits, cell) and how to record them."""
    worlds, seen, described = [], set(), []
    for v in batch.variants:
        key = (v.plan.fingerprint(), tuple(v.blocked_exits), float(v.cell))
        if key in seen:
            continue
        seen.add(key)
        worlds.append(build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits))
        described.append({"variant": v.name, "plan": key[0], "blocked_exits": list(key[1]), "cell": key[2]})
    return worlds, described


def _ensure(batch: Batch, base: str, folder: Path, steps: int, args: argparse.Namespace) -> dict[str, Any]:
    """The adapted model's record: the one in ``folder`` when made with these settings, else a new one."""
    cfg = AdaptConfig(steps=steps, seed=batch.seed)
    rules = batch.variants[0].sim.replace(track_exposure=False)
    worlds, described = _site(batch)
    settings = {
        "base": shooter_label(base),
        "base_fingerprint": check_shooter(base),
        "steps": steps,
        "seed": batch.seed,
        "adapt": cfg.to_dict(),
        "rules": rules.to_dict(),
        "worlds": described,
    }
    restart = getattr(args, "restart", False)
    info = read_adaptation(folder) if not restart else None
    if reusable(info, settings):
        say(
            args,
            f"reusing the adapted shooter in {folder} ({info['trained_steps']:,} steps, seed {info['seed']}, "
            f"weights {info['weights_sha256'][:12]})",
        )
        return info
    if info is not None:
        raise ConfigError(
            f"{folder}: holds a shooter adapted with other settings "
            f"({', '.join(settings_changes(info, settings))}); rerun with --restart to train it "
            f"again (the runs made with it go too), or use another --out"
        )
    if len({v.sim.replace(track_exposure=False).to_dict().__repr__() for v in batch.variants}) > 1:
        say(args, f"--adapt: the variants run under different rules; adapting under {batch.variants[0].name}'s")
    from asi_design.policy.adapt import adapt_model  # torch and stable-baselines3 load only to train (2-4 s)

    say(
        args,
        f"adapting {shooter_label(base)} to {len(worlds)} world{'s' * (len(worlds) != 1)} for {steps:,} steps "
        f"(seed {batch.seed}, {cfg.rollout_envs} envs x {cfg.n_steps} steps a rollout)",
    )
    done = adapt_model(
        None if base == "ppo" else base,
        worlds,
        rules,
        cfg,
        folder,
        settings=settings,
        progress=not getattr(args, "quiet", False),
        command=command_line(args),
    )
    i = done.info
    harm = (
        f"; harm in training {i['harm_rate_first']:.1f} % -> {i['harm_rate_last']:.1f} %"
        if i["harm_rate_first"] is not None
        else ""
    )
    if i.get("reward_per_step_first") is not None:
        harm += f"; reward per step {i['reward_per_step_first']:+.4f} -> {i['reward_per_step_last']:+.4f}"
    say(
        args,
        f"adapted in {i['train_wall_s']:.1f} s ({i['steps_per_s']:,.0f} steps/s){harm}; "
        f"weights {i['weights_sha256'][:12]}",
    )
    return i


def prepare(batch: Batch, out: Path, args: argparse.Namespace) -> tuple[Batch, dict[str, Any] | None]:
    """``batch`` as it will run: adapted (``--adapt``) and with ``--shooters``'s envelope; and the report's record.

    Returns the batch and what the report says of the adapted shooter (``None`` without ``--adapt``).

    Raises:
        ConfigError: ``ppo-adapted`` listed without ``--adapt``, nothing learned to adapt, or a
            folder holding a shooter adapted with other settings.
    """
    shooters = list(getattr(args, "shooters", None) or ())
    steps = getattr(args, "adapt", None)
    if steps is None:
        if ADAPTED_NAME in shooters:
            raise ConfigError(
                f"--shooters {ADAPTED_NAME} is the model --adapt STEPS trains: add --adapt (e.g. --adapt 200k)"
            )
        return (with_shooters(batch, shooters) if shooters else batch), None
    steps = capped(args, "steps", steps, "--adapt")
    base = _base(batch, args, shooters)
    folder = Path(out) / ADAPTED_NAME
    info = _ensure(batch, base, folder, steps, args)
    spec = str(folder)
    sid = check_shooter(spec)
    batch = dataclasses.replace(
        batch,
        variants=tuple(
            dataclasses.replace(v, shooter=spec, shooter_id=sid) if v.shooter == base else v for v in batch.variants
        ),
    )
    if shooters:
        shooters = [spec if s == ADAPTED_NAME else s for s in shooters]
        if spec not in shooters:  # beside the model it was adapted from, else last
            at = shooters.index(base) + 1 if base in shooters else len(shooters)
            shooters.insert(at, spec)
        batch = with_shooters(batch, shooters)
    report = {k: info.get(k) for k in _REPORTED if k in info}
    report.update(
        {
            "model": f"{ADAPTED_NAME}/",
            "worlds": len(info["settings"]["worlds"]),
            "base_fingerprint": info["settings"]["base_fingerprint"],
        }
    )
    return batch, report


def adapted_result(info: dict[str, Any] | None) -> dict[str, Any]:
    """What ``--json`` adds for the adapted shooter."""
    return {"adapted_shooter": info} if info else {}
