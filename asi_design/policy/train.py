"""Training the generalised PPO shooter with stable-baselines3 on procedurally generated offices.

The study's Table 1 maps onto SB3 as :mod:`asi_design.policy.config` lists (entropy is a
callback: SB3 takes only a constant), observations normalised (``VecNormalize``, observations
only). Each episode draws one of ``layouts`` generated plans
(seeds ``layout_seed ..``), so the shooter learns offices, not one office; held-out layouts
use seeds from :data:`HELD_OUT_SEED` on.

Checkpoints are state dicts and JSON (no pickles), so ``--resume`` is as safe as loading.
"""

from __future__ import annotations

import csv
import json
import math
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np
import stable_baselines3
import torch
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import VecNormalize
from tqdm import tqdm

from asi_design.core.canonical import plain
from asi_design.core.defaults import CELL
from asi_design.core.errors import ModelError
from asi_design.core.files import atomic_output
from asi_design.core.version import __version__
from asi_design.policy.config import CURRICULA, TrainConfig
from asi_design.policy.model import actor_state_from_sb3, save_model
from asi_design.policy.vecenv import ShooterVecEnv, with_policy_inputs
from asi_design.policy.warm_start import check_frozen, freeze_base, warm_start
from asi_design.sim import SimConfig
from asi_design.sim.config import STUDY_EPISODE_RULES
from asi_design.world.build import build_world
from asi_design.world.generate import GeneratorConfig, generate_plan
from asi_design.world.generate_building import BuildingConfig, generate_building

__all__ = [
    "HELD_OUT_SEED",
    "TrainConfig",
    "curriculum_configs",
    "plot_learning_curve",
    "train",
    "training_sim_config",
    "training_worlds",
    "versions",
]

HELD_OUT_SEED = 1_000_000


def versions() -> dict[str, str]:
    return {
        "asi_design": __version__,
        "python": platform.python_version(),
        "torch": torch.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "numpy": np.__version__,
        "numba": numba.__version__,
    }


def training_worlds(n: int, *, seed: int = 0, cell: float = CELL, progress: bool = False, curriculum: str = "office"):
    """Rasterised generated layouts ``seed .. seed + n - 1`` as ``(Grid, NavFields)`` pairs.

    ``curriculum`` names a mix of generator settings (:data:`~asi_design.policy.config.CURRICULA`):
    its shares take consecutive seeds, so layout ``seed + i`` is always the same plan.
    """
    out = []
    configs = curriculum_configs(n, curriculum)
    for i, config in enumerate(
        tqdm(configs, desc="layouts", unit="plan", disable=not progress, file=sys.stderr, leave=False)
    ):
        make = generate_building if isinstance(config, BuildingConfig) else generate_plan
        out.append(build_world(make(seed + i, config=config), cell=cell))
    return out


def curriculum_configs(n: int, curriculum: str) -> list[GeneratorConfig | BuildingConfig]:
    """The generator settings of layouts ``0 .. n - 1`` of a curriculum: its shares, in order."""
    mix = CURRICULA[curriculum]
    bounds = np.cumsum([share for share, _ in mix]) / sum(share for share, _ in mix) * n
    return [mix[min(int(np.searchsorted(bounds, i, side="right")), len(mix) - 1)][1] for i in range(n)]


def _generators(curriculum: str) -> str:
    """The generator(s) a curriculum draws from, as the metadata names them (comma-separated)."""
    kinds = {isinstance(config, BuildingConfig) for _, config in CURRICULA[curriculum]}
    return ",".join(
        name for is_b, name in ((False, "asi_design.generate"), (True, "asi_design.generate_building")) if is_b in kinds
    )


def training_sim_config(cfg: TrainConfig) -> SimConfig:
    """The rules a shooter learns under: ``cfg.preset`` with the study's episode rules.

    Whatever the preset says about when an incident ends, training keeps the study's episode
    (an exterior-wall touch ends it, so do 20 s without a new target, nobody responds:
    :data:`~asi_design.sim.config.STUDY_EPISODE_RULES`), the episode the shipped model learned in.
    """
    rules = STUDY_EPISODE_RULES if cfg.episode == "study" else {}
    return SimConfig.preset(cfg.preset, occupants_range=tuple(cfg.occupants_range), **rules)


def _make(cfg: TrainConfig, worlds):
    torch.set_num_threads(cfg.torch_threads)
    sim_cfg = training_sim_config(cfg)
    venv = ShooterVecEnv(worlds, n_envs=cfg.n_envs, seed=cfg.seed, config=sim_cfg)
    venv = with_policy_inputs(venv, frames=cfg.frame_stack, memory=cfg.memory())
    venv = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=10.0, gamma=cfg.gamma)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        # SB3's own schedule over progress_remaining (1 -> 0): the whole run, start to end.
        learning_rate=LinearSchedule(cfg.learning_rate, cfg.learning_rate_final, 1.0),
        clip_range=LinearSchedule(cfg.clip_range, cfg.clip_range_final, 1.0),
        ent_coef=cfg.ent_coef,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        policy_kwargs={"net_arch": {"pi": list(cfg.hidden), "vf": list(cfg.hidden)}},
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )
    return model, venv, sim_cfg


class _Callbacks(BaseCallback):
    """Entropy schedule, 50k-step summaries, checkpoints and the progress bar, in one SB3 callback.

    SB3 takes only a constant entropy coefficient, so the callback sets it before each rollout
    from its own :class:`~stable_baselines3.common.utils.LinearSchedule`. The progress it reads
    is SB3's own formula, ``1 - num_timesteps / total`` (``total`` the run's whole ``cfg.steps``,
    which is what SB3 counts to, resumed or not), computed here from public attributes: SB3's
    ``_current_progress_remaining`` is private, and a resumed run's would say 1.0 until its
    first rollout ended.
    """

    def __init__(self, cfg: TrainConfig, out: Path, total: int, start: int, progress: bool, meta: dict):
        super().__init__()
        self.cfg, self.out, self.total, self.meta = cfg, out, total, meta
        self.ent_schedule = LinearSchedule(cfg.ent_coef, cfg.ent_coef_final, 1.0)
        self.progress_remaining = 1.0 - start / total
        self.next_summary = (start // cfg.summary_every + 1) * cfg.summary_every
        self.next_ckpt = (start // cfg.checkpoint_every + 1) * cfg.checkpoint_every
        self.rewards: list[float] = []
        self.harm: list[float] = []
        self.t0 = time.time()
        self.start = start
        self.bar = None
        if progress:
            self.bar = tqdm(
                total=total,
                initial=start,
                unit="step",
                unit_scale=True,
                file=sys.stderr,
                desc="training",
                dynamic_ncols=True,
            )

    def _on_rollout_start(self) -> None:
        # the progress SB3 set the learning rate and clip range from for the update just made
        self.progress_remaining = 1.0 - self.model.num_timesteps / self.total
        self.model.ent_coef = self.ent_schedule(self.progress_remaining)

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        dones = self.locals["dones"]
        if dones.any():
            counts = self.training_env.venv.sim.finished_counts
            for i in np.flatnonzero(dones):
                self.rewards.append(float(infos[i]["episode"]["r"]))
                n = int(counts["occupants"][i])
                self.harm.append(int(counts["harmed"][i]) / n if n else 0.0)
        t = self.num_timesteps
        if self.bar is not None:
            self.bar.n = min(t, self.total)
            self.bar.refresh() if t % (self.cfg.n_envs * 16) == 0 else None
        if t >= self.next_summary:
            self._summary(t)
            self.next_summary += self.cfg.summary_every
        if t >= self.next_ckpt:
            _save_checkpoint(self.model, self.out, t, self.cfg, self.meta)
            self.next_ckpt += self.cfg.checkpoint_every
        return True

    def _summary(self, t: int) -> None:
        """Append one row to ``progress.csv``, the columns in this order on every run.

        Not SB3's CSV logger (``logger.configure(folder, ["csv"])``): it writes the columns in the
        order a ``set`` of the keys iterates in, which changes from process to process with
        Python's string hashing (``step`` would not stay first, where the tests and a diff of
        ``docs/shooter_progress.csv`` look), and it opens the file with ``"w+"``, which would drop
        the rows written before a ``--resume``.
        """
        row = {
            "step": t,
            "episodes": len(self.rewards),
            "mean_reward": round(float(np.mean(self.rewards)), 4) if self.rewards else None,
            "harm_rate": round(float(np.mean(self.harm)), 4) if self.harm else None,
            "ent_coef": round(float(self.model.ent_coef), 6),
            "learning_rate": float(self.model.lr_schedule(self.progress_remaining)),
            "wall_s": round(time.time() - self.t0, 2),
            "steps_per_s": round((t - self.start) / max(1e-9, time.time() - self.t0), 1),
        }
        self.rewards, self.harm = [], []
        path = self.out / "progress.csv"
        new = not path.exists()
        with path.open("a", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(row))
            if new:
                w.writeheader()
            w.writerow(row)
        if self.bar is not None:
            self.bar.set_postfix(reward=row["mean_reward"], harm=row["harm_rate"], refresh=False)

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.n = min(self.num_timesteps, self.total)
            self.bar.close()


def _policy_meta(cfg: TrainConfig, sim_cfg, steps: int, command: str, started: dict | None = None) -> dict[str, Any]:
    memory = cfg.memory()
    meta = {
        "kind": "ppo",
        "obs_dim": (int(sim_cfg.obs_dim) + (memory.dim if memory else 0)) * cfg.frame_stack,
        "frame_stack": int(cfg.frame_stack),
        "memory_map": memory.to_dict() if memory else None,
        "n_actions": 5,
        "hidden": list(cfg.hidden),
        "train_config": cfg.to_dict(),
        "sim_config": sim_cfg.to_dict(),
        "steps": int(steps),
        "seed": cfg.seed,
        "command": command,
        "layouts": {
            "generator": _generators(cfg.curriculum),
            "seeds": [cfg.layout_seed, cfg.layout_seed + cfg.layouts - 1],
        },
        "versions": versions(),
    }
    if started is not None:
        meta["init_from"] = started  # the trained model this run began from (policy.warm_start)
    return meta


def _save_checkpoint(model, out: Path, steps: int, cfg: TrainConfig, meta: dict) -> Path:
    ck = out / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    venv = model.get_env()
    state = {f"policy.{k}": v for k, v in model.policy.state_dict().items()}
    state.update(_flatten("optim", model.policy.optimizer.state_dict()))
    path = ck / f"step-{steps:09d}.pt"
    with atomic_output(path) as tmp:
        torch.save(state, tmp)
    info = {
        **meta,
        "steps": int(steps),
        "obs_mean": venv.obs_rms.mean,
        "obs_var": venv.obs_rms.var,
        "obs_count": float(venv.obs_rms.count),
        "optim": _optim_meta(model.policy.optimizer.state_dict()),
    }
    with atomic_output(path.with_suffix(".json")) as tmp:
        tmp.write_text(json.dumps(plain(info), indent=1, sort_keys=True))
    old = sorted(ck.glob("step-*.pt"))[: -cfg.keep_checkpoints]
    for p in old:
        p.unlink(missing_ok=True)
        p.with_suffix(".json").unlink(missing_ok=True)
    return path


def _flatten(prefix: str, optim_state: dict) -> dict:
    out = {}
    for pid, st in optim_state["state"].items():
        for name, v in st.items():
            out[f"{prefix}.{pid}.{name}"] = v if hasattr(v, "dtype") else torch.tensor(v)
    return out


def _optim_meta(optim_state: dict) -> dict:
    return {
        "param_groups": [
            {k: v for k, v in g.items() if k != "params"} | {"params": list(g["params"])}
            for g in optim_state["param_groups"]
        ]
    }


def _load_checkpoint(model, path: Path) -> int:
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        info = json.loads(path.with_suffix(".json").read_text())
    except Exception as exc:
        raise ModelError(
            f"{path}: unreadable checkpoint ({exc.__class__.__name__}: {str(exc).splitlines()[0][:160]})"
        ) from None
    model.policy.load_state_dict({k[len("policy.") :]: v for k, v in state.items() if k.startswith("policy.")})
    optim = {"state": {}, "param_groups": info["optim"]["param_groups"]}
    for k, v in state.items():
        if k.startswith("optim."):
            _, pid, name = k.split(".", 2)
            optim["state"].setdefault(int(pid), {})[name] = v
    model.policy.optimizer.load_state_dict(optim)
    venv = model.get_env()
    venv.obs_rms.mean = np.asarray(info["obs_mean"], np.float64)
    venv.obs_rms.var = np.asarray(info["obs_var"], np.float64)
    venv.obs_rms.count = float(info["obs_count"])
    model.num_timesteps = int(info["steps"])
    return int(info["steps"])


def train(
    cfg: TrainConfig, out: str | Path, *, resume: bool = False, progress: bool = True, command: str = "", worlds=None
) -> Path:
    """Train, write ``out/shooter.pt`` + ``.npz`` + ``.json`` + ``.policy.npz``, ``progress.csv`` and a learning curve.

    Returns the model path. With ``resume``, continues from the newest checkpoint in ``out``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if worlds is None:
        worlds = training_worlds(
            cfg.layouts, seed=cfg.layout_seed, cell=cfg.cell, progress=progress, curriculum=cfg.curriculum
        )
    model, venv, sim_cfg = _make(cfg, worlds)
    start = 0
    cks = sorted((out / "checkpoints").glob("step-*.pt")) if resume else []
    if cks:
        start = _load_checkpoint(model, cks[-1])
    elif not resume and (out / "progress.csv").exists():
        (out / "progress.csv").unlink()
    started = None
    if cfg.init_from is not None:
        # A resumed run has its weights from the checkpoint, which also records how the run began.
        started = (
            json.loads(cks[-1].with_suffix(".json").read_text()).get("init_from")
            if cks
            else warm_start(
                model,
                venv,
                None if cfg.init_from == "shipped" else cfg.init_from,
                memory=cfg.memory(),
                warmup=cfg.init_warmup,
                centred=cfg.tune == "new-inputs",
            )
        )
        if cfg.tune == "new-inputs":
            freeze_base(model, venv, int(started["obs_dim"]))
    remaining = max(0, cfg.steps - start)
    meta = _policy_meta(cfg, sim_cfg, cfg.steps, command, started)
    cb = _Callbacks(cfg, out, cfg.steps, start, progress, meta)
    t0 = time.time()
    if remaining:
        # SB3 derives progress_remaining from num_timesteps / _total_timesteps, so a resumed run
        # continues the schedules where they stopped.
        model.learn(
            total_timesteps=remaining, callback=cb, reset_num_timesteps=not resume or start == 0, progress_bar=False
        )
    wall = time.time() - t0
    steps = int(model.num_timesteps)
    if cfg.tune == "new-inputs" and started is not None:
        check_frozen(model, None if cfg.init_from == "shipped" else cfg.init_from, int(started["obs_dim"]))

    meta = _policy_meta(cfg, sim_cfg, steps, command, started)
    meta["train_wall_s"] = round(wall, 1)
    meta["train_steps_per_s"] = round((steps - start) / wall, 1) if wall > 0 and steps > start else None
    full = model.policy.state_dict()  # actor and critic: the model exports to SB3 completely (export-model)
    path = save_model(
        out / "shooter.pt",
        policy_state=actor_state_from_sb3(full, list(cfg.hidden)),
        obs_mean=venv.obs_rms.mean,
        obs_var=venv.obs_rms.var,
        meta=meta,
        clip_obs=float(venv.clip_obs),
        epsilon=float(venv.epsilon),
        full_policy=full,
        obs_count=float(venv.obs_rms.count),
    )
    plot_learning_curve(out)
    return path


def plot_learning_curve(out: Path, *, marks: dict[int, str] | None = None) -> Path | None:
    """``out/learning_curve.png`` from ``out/progress.csv``; ``marks``: dashed lines at steps, labelled."""
    path = out / "progress.csv"
    if not path.exists():
        return None
    rows = list(csv.DictReader(path.open()))
    if not rows:
        return None
    step = np.array([int(r["step"]) for r in rows])
    eps = np.array([int(r["episodes"] or 0) for r in rows], float)
    rew = np.array([float(r["mean_reward"]) if r["mean_reward"] not in ("", "None") else math.nan for r in rows])
    harm = np.array([100 * float(r["harm_rate"]) if r["harm_rate"] not in ("", "None") else math.nan for r in rows])
    fig = Figure(figsize=(7, 3.6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    ax2 = ax.twinx()
    # A summary row averages the episodes that ended in its 50,000 steps: a handful when episodes
    # are whole incidents (3,000 steps), so the lines are also drawn as means over the episodes
    # of the last 1 M steps, each row weighted by its episode count.
    span = max(1, 1_000_000 // max(int(np.median(np.diff(step))) if len(step) > 1 else 1, 1))
    for axis, y, colour, label in (
        (ax, rew, "tab:blue", "mean episode reward"),
        (ax2, harm, "tab:red", "harm rate (%)"),
    ):
        axis.plot(step, y, color=colour, lw=0.6, alpha=0.3)
        w = np.where(np.isnan(y), 0.0, eps)
        num = np.convolve(np.nan_to_num(y) * w, np.ones(span), mode="full")[: len(y)]
        den = np.convolve(w, np.ones(span), mode="full")[: len(y)]
        with np.errstate(invalid="ignore", divide="ignore"):
            axis.plot(step, np.where(den > 0, num / den, np.nan), color=colour, lw=1.8)
        axis.set_ylabel(label, color=colour)
    for at, label in (marks or {}).items():
        ax.axvline(at, color="0.4", lw=1.0, ls="--")
        ax.annotate(
            label,
            (at, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(4, -12),
            textcoords="offset points",
            fontsize=8,
            color="0.3",
        )
    ax.set_xlabel("training steps")
    ax.set_title("PPO shooter learning curve (generated layouts)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    target = out / "learning_curve.png"
    fig.savefig(target)
    return target
