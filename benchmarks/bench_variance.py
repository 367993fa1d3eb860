"""Variance reduction for the comparisons, measured: every ratio of docs/variance.md, as one JSON object.

    .venv/bin/python benchmarks/bench_variance.py [--runs 400] [--study-runs 100] [--seed 0]
                                                  [--mean-runs 4000] [--shooter ppo] [--cache DIR]
                                                  [--skip-probes] [--skip-study]

What it simulates (one process, the simulator called directly, no run store; default preset,
``--shooter``, the numbers ``compare`` and ``study`` would store for the same seeds):

- ``wing``: ``layouts/office.yaml`` and ``examples/office_wing_walls.yaml``, ``--runs`` runs each,
  paired (both with ``--seed``), as ``asi-design compare`` runs them;
- ``probes`` (skipped with ``--skip-probes``), the office again with the same seed and so the same
  starts, the shooter's sampling noise altered: ``twin`` (an independent noise stream: the share
  of the outcome's variance the starts fix, the most any pre-treatment covariate can explain),
  ``anti`` (antithetic noise, ``u -> 1 - u``) and ``wing_twin`` (the wing walls with the twin's
  noise: what sharing the noise between designs is worth). The noise is altered by wrapping
  ``asi_design.shooters.ppo.episode_uniforms`` here, for the measurement only, on the shooter's
  numpy path (the same actions as a compiled one); a probe that changes no path stops the run;
- ``study`` (skipped with ``--skip-study``): ``layouts/office.usda``, the exits study's 22
  configurations (0-2 of 6 exits blocked) as independent groups, each with the seed
  ``asi-design study exits`` gives it, ``--study-runs`` runs each; and ``study_paired``: full
  access and the six one-blocked configurations, all with ``--seed`` (``--paired``).

Covariates (``asi_design.runs.covariates``) come from simulator resets on each plan with no exit
blocked, their known mean from ``--mean-runs`` resets of other run indices. Each estimator's
``variance_ratio`` is its squared standard error over the plain estimate's on the same runs
(below 1: fewer runs for the same CI width). ``--cache DIR`` keeps each simulated piece as an
``.npz`` so the analysis can be rerun without simulating (same seed, runs and plans: same file).

Defaults: 4,900 simulated runs (7 min on the shared 2-core machine; 20 s from a full cache), the
numbers in docs/variance.md.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from asi_design.analysis._dist import chi2_sf, t_ppf
from asi_design.analysis.adjust import (
    control_variate_mean,
    independent_adjusted_difference,
    paired_adjusted_difference,
)
from asi_design.io.registry import load_plan
from asi_design.runs.covariates import COVARIATES, covariate_mean, run_covariates
from asi_design.runs.study import exit_study
from asi_design.runs.variant import make_variant
from asi_design.shooters.registry import shooter_from_spec
from asi_design.sim.simulator import run_episodes
from asi_design.world.build import build_world
from asi_design.world.building import label_rooms

OUTCOMES = ("harm", "evac")
BASE = list(COVARIATES)  # near_spawn, in_view
_TWIN_SALT = 0x5A5A5  # the twin's noise stream: the PPO shooter's own, xor this


# ---------------------------------------------------------------------- simulation
@contextlib.contextmanager
def _noise(mode: str | None):
    """The PPO shooter's sampling uniforms as they are (None), from another stream, or antithetic."""
    from asi_design.shooters import ppo

    orig = ppo.episode_uniforms
    if mode == "twin":
        ppo.episode_uniforms = lambda state, stream, n=None: orig(state, stream ^ _TWIN_SALT, n)
    elif mode == "anti":
        ppo.episode_uniforms = lambda state, stream, n=None: 1.0 - orig(state, stream, n)
    try:
        yield
    finally:
        ppo.episode_uniforms = orig


def _first_room(traj: np.ndarray, grid, rooms: np.ndarray) -> int:
    """The first room (of the baseline's labels) the shooter's path enters after the one it starts in; -1: none."""
    rc = grid.world_to_cell(traj)
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < grid.ny) & (rc[:, 1] >= 0) & (rc[:, 1] < grid.nx)
    lab = np.full(len(rc), -1)
    lab[ok] = rooms[rc[ok, 0], rc[ok, 1]]
    start = next((v for v in lab if v >= 0), -1)
    return int(next((v for v in lab if v >= 0 and v != start), -1))


def _numpy_shooter(shooter):
    """The same PPO shooter drawing its uniforms in Python, where :func:`_noise` can reach them.

    A compiled actor (``PPOShooter(compiled=True)``, where it exists) computes the uniforms in its
    own code, so the wrapper would not change them; the numpy path gives the same actions.
    """
    from asi_design.shooters.ppo import PPOShooter

    if not isinstance(shooter, PPOShooter):
        raise SystemExit("the probes alter the PPO shooter's noise: use a PPO shooter or --skip-probes")
    try:
        return PPOShooter(model=shooter.model, deterministic=shooter.deterministic, compiled=False)
    except TypeError:  # a PPOShooter without a compiled path already draws in Python
        return PPOShooter(model=shooter.model, deterministic=shooter.deterministic)


def _simulate(variant, *, seed: int, runs: int, shooter, base_grid, rooms, noise: str | None = None) -> dict:
    world = build_world(variant.plan, cell=variant.cell, blocked_exits=variant.blocked_exits)
    if noise is not None:
        shooter = _numpy_shooter(shooter)
        plain = run_episodes(world, shooter, n_runs=min(runs, 8), seed=seed, config=variant.sim)
    with _noise(noise):
        recs = run_episodes(world, shooter, n_runs=runs, seed=seed, config=variant.sim)
    if noise is not None and all(r.shooter_trajectory == p.shooter_trajectory for r, p in zip(recs, plain)):
        raise SystemExit(f"the {noise} noise changed no path: the shooter no longer draws through episode_uniforms")
    return {
        "harm": np.array([r.harm_rate for r in recs]),
        "evac": np.array([r.evacuation_rate for r in recs]),
        "key": np.array([r.episode_key for r in recs], np.uint64),
        "room": np.array([_first_room(np.asarray(r.shooter_trajectory), base_grid, rooms) for r in recs]),
    }


def _cached(cache: Path | None, name: str, make):
    """``make()``'s dict of variant -> arrays, kept in ``cache/name.npz`` when a cache is given."""
    path = cache / f"{name}.npz" if cache else None
    if path is not None and path.exists():
        z = np.load(path)
        out: dict[str, dict] = {}
        for k in z.files:
            v, col = k.rsplit("|", 1)
            out.setdefault(v, {})[col] = z[k]
        return out, True
    out = make()
    if path is not None:
        cache.mkdir(parents=True, exist_ok=True)
        np.savez(path, **{f"{v}|{c}": a for v, d in out.items() for c, a in d.items()})
    return out, False


# ---------------------------------------------------------------------- estimators not kept
def _post_stratified(a, sa, b, sb, min_per_arm: int = 5) -> tuple[float, float]:
    """Independent groups post-stratified on ``s`` (strata with < ``min_per_arm`` runs in an arm pooled)."""
    a, b, sa, sb = map(np.asarray, (a, b, sa, sb))
    levels = np.union1d(sa, sb)
    small = [s for s in levels if (sa == s).sum() < min_per_arm or (sb == s).sum() < min_per_arm]
    sa = np.where(np.isin(sa, small), -99, sa)
    sb = np.where(np.isin(sb, small), -99, sb)
    n = a.size + b.size
    est = var = 0.0
    for s in np.union1d(sa, sb):
        ya, yb = a[sa == s], b[sb == s]
        if ya.size < 2 or yb.size < 2:  # the pooled rest may still be too small: leave it to the others
            continue
        w = (ya.size + yb.size) / n
        est += w * (yb.mean() - ya.mean())
        var += w**2 * (ya.var(ddof=1) / ya.size + yb.var(ddof=1) / yb.size)
    return float(est), float(var)


def _shift_vs_plain(a, sa, b, sb, *, reps: int, rng) -> dict:
    """How far post-stratifying moves the paired runs' estimate from the plain one, with a bootstrap SE.

    Both estimate the same difference if the strata are pre-treatment; a shift beyond its SE says
    the design moved the strata and the post-stratified estimate is biased.
    """
    shift = _post_stratified(a, sa, b, sb)[0] - float(np.mean(b) - np.mean(a))
    boots = []
    for _ in range(reps):
        i = rng.integers(0, len(a), len(a))
        boots.append(_post_stratified(a[i], sa[i], b[i], sb[i])[0] - float(b[i].mean() - a[i].mean()))
    se = float(np.std(boots, ddof=1))
    z = shift / se if se > 0 else math.nan  # all strata pooled into one: nothing moved
    return {"shift_from_plain": round(shift, 5), "shift_se": round(se, 5), "shift_z": _r(z)}


def _welch_var(a, b) -> float:
    return float(np.var(a, ddof=1) / len(a) + np.var(b, ddof=1) / len(b))


def _chi2_same(sa, sb, min_count: int = 5) -> float:
    """p of the chi-squared test that two groups' strata come from one distribution."""
    levels = np.union1d(sa, sb)
    tab = np.array([[(sa == s).sum(), (sb == s).sum()] for s in levels], float)
    big = tab.sum(axis=1) >= min_count
    tab = np.vstack([tab[big], tab[~big].sum(axis=0, keepdims=True)]) if (~big).any() else tab
    tab = tab[tab.sum(axis=1) > 0]
    exp = tab.sum(axis=1, keepdims=True) * tab.sum(axis=0, keepdims=True) / tab.sum()
    stat = float(((tab - exp) ** 2 / exp).sum())
    return chi2_sf(stat, (tab.shape[0] - 1) * (tab.shape[1] - 1))


def _heading_quadrant(world, config, seed: int, runs: int) -> np.ndarray:
    """The shooter's starting heading, in quadrants: a pre-treatment stratum."""
    from asi_design.sim.simulator import Simulator

    sim = Simulator(world, config=config, n_envs=runs, seed=seed, max_episodes=runs, record=False)
    sim.reset()
    h = sim.shooter_pose()[:, 2]
    return np.floor((h + math.pi) / (math.pi / 2)).astype(int).clip(0, 3)


def _room_counts_cv(y: np.ndarray, counts: np.ndarray, lam: float = 100.0, folds: int = 10) -> float:
    """Cross-fitted R^2 of a ridge regression of ``y`` on the occupants per room (a richer covariate set)."""
    keep = counts.std(axis=0) > 0
    x = counts[:, keep]
    idx = np.arange(len(y))
    pred = np.zeros(len(y))
    for f in range(folds):
        te, tr = idx % folds == f, idx % folds != f
        mu, sd = x[tr].mean(axis=0), x[tr].std(axis=0) + 1e-12
        z = (x[tr] - mu) / sd
        b = np.linalg.solve(z.T @ z + lam * np.eye(z.shape[1]), z.T @ (y[tr] - y[tr].mean()))
        pred[te] = y[tr].mean() + ((x[te] - mu) / sd) @ b
    return float(1.0 - ((y - pred) ** 2).mean() / y.var())


def _room_counts(world, config, seed: int, runs: int) -> np.ndarray:
    from asi_design.sim.simulator import Simulator

    grid = world[0]
    rooms, n = label_rooms(grid)
    sim = Simulator(world, config=config, n_envs=runs, seed=seed, max_episodes=runs, record=False)
    sim.reset()
    out = np.zeros((runs, n))
    for i in range(runs):
        rc = grid.world_to_cell(sim.occupants(i)["xy"])
        lab = rooms[rc[:, 0], rc[:, 1]]
        out[i] = np.bincount(lab[lab >= 0], minlength=n)[:n]
    return out


# ---------------------------------------------------------------------- checks with a known difference
def _coverage_paired(a, b, x, mu_pop, *, reps: int, n: int, shift: float, slope: float, rng) -> dict:
    """Bootstrap ``n`` pairs of the real runs, plant ``b += shift + slope (x0 - mean x0)``: bias and coverage.

    The bootstrap's population is the given runs, so its covariate mean (``mu_pop``) and true
    difference (their mean difference plus ``shift``) are known exactly.
    """
    truth = float((b - a).mean()) + shift
    bb = b + shift + slope * (x[:, 0] - mu_pop[0])
    est, plain, cov_a, cov_p, z = [], [], 0, 0, []
    for _ in range(reps):
        i = rng.integers(0, len(a), n)
        r = paired_adjusted_difference(a[i], bb[i], x[i], x_mean=mu_pop)
        est.append(r.estimate)
        plain.append(r.plain)
        cov_a += r.ci_low <= truth <= r.ci_high
        h = t_ppf(0.975, n - 1) * r.plain_se
        cov_p += r.plain - h <= truth <= r.plain + h
        z.append((r.estimate - truth) / r.se)
    est, plain = np.array(est), np.array(plain)
    return {
        "truth": round(truth, 5),
        "reps": reps,
        "pairs": n,
        "planted_shift": shift,
        "planted_slope": slope,
        "bias_adjusted": round(float(est.mean() - truth), 5),
        "bias_se": round(float(est.std(ddof=1) / math.sqrt(reps)), 5),
        "bias_plain": round(float(plain.mean() - truth), 5),
        "coverage_adjusted": round(cov_a / reps, 3),
        "coverage_plain": round(cov_p / reps, 3),
        "empirical_variance_ratio": round(float(est.var() / plain.var()), 3),
        "sd_of_z": round(float(np.std(z, ddof=1)), 3),
    }


def _coverage_independent(y, x, *, reps: int, n: int, shift: float, rng, x_mean=None) -> dict:
    """Two independent bootstrap groups of ``n`` from the same runs, ``shift`` planted in the second."""
    est, plain, cov_a, cov_p = [], [], 0, 0
    mu = x.mean(axis=0) if x_mean is None else x_mean
    for _ in range(reps):
        ia, ib = rng.integers(0, len(y), n), rng.integers(0, len(y), n)
        r = independent_adjusted_difference(y[ia], x[ia], y[ib] + shift, x[ib], x_mean=mu)
        est.append(r.estimate)
        plain.append(r.plain)
        cov_a += r.ci_low <= shift <= r.ci_high
        va = _welch_var(y[ia], y[ib])
        h = t_ppf(0.975, 2 * n - 2) * math.sqrt(va)
        cov_p += r.plain - h <= shift <= r.plain + h
    est, plain = np.array(est), np.array(plain)
    return {
        "truth": shift,
        "reps": reps,
        "runs_per_group": n,
        "bias_adjusted": round(float(est.mean() - shift), 5),
        "bias_se": round(float(est.std(ddof=1) / math.sqrt(reps)), 5),
        "bias_plain": round(float(plain.mean() - shift), 5),
        "coverage_adjusted": round(cov_a / reps, 3),
        "coverage_plain": round(cov_p / reps, 3),
        "empirical_variance_ratio": round(float(est.var() / plain.var()), 3),
    }


# ---------------------------------------------------------------------- the analyses
def _r(v: float) -> float:
    return round(float(v), 3)


def _wing(args, cache, shooter) -> dict:
    base = make_variant(load_plan(ROOT / "layouts" / "office.yaml"), name="office", shooter=args.shooter)
    wing = make_variant(
        load_plan(ROOT / "examples" / "office_wing_walls.yaml"), name="office_wing_walls", shooter=args.shooter
    )
    world = build_world(base.plan, cell=base.cell)
    grid = world[0]
    rooms, _ = label_rooms(grid)
    tag = f"{args.shooter}-s{args.seed}-n{args.runs}-{base.plan.fingerprint()[:8]}-{wing.plan.fingerprint()[:8]}"
    sim = lambda v, noise=None: _simulate(
        v, seed=args.seed, runs=args.runs, shooter=shooter, base_grid=grid, rooms=rooms, noise=noise
    )
    t = time.perf_counter()
    runs, hit = _cached(cache, f"wing-{tag}", lambda: {"office": sim(base), "wing": sim(wing)})
    probes = {}
    if not args.skip_probes:
        for name, v, noise in (("twin", base, "twin"), ("anti", base, "anti"), ("wing_twin", wing, "twin")):
            made, _ = _cached(cache, f"{name}-{tag}", lambda name=name, v=v, noise=noise: {name: sim(v, noise)})
            probes[name] = made[name]
    sim_s = time.perf_counter() - t
    cov = run_covariates(world, base.sim, seed=args.seed, n_runs=args.runs)
    assert np.array_equal(cov.episode_key, runs["office"]["key"]), "covariates and runs must share their keys"
    mean = covariate_mean(world, base.sim, n_runs=args.mean_runs)
    x = cov.select(BASE)
    mu, mu_cov = mean.select(BASE)
    heading = _heading_quadrant(world, base.sim, args.seed, args.runs)
    room_counts = _room_counts(world, base.sim, args.seed, args.runs)
    out: dict = {
        "runs_per_design": args.runs,
        "seed": args.seed,
        "paired": True,
        "simulated_s": round(sim_s, 1),
        "from_cache": hit,
        "covariates": BASE,
        "covariate_mean": dict(zip(BASE, np.round(mu, 3).tolist())),
        "covariate_mean_resets": mean.n,
        "outcomes": {},
    }
    rng = np.random.default_rng(args.seed)
    for m in OUTCOMES:
        a, b = runs["office"][m], runs["wing"][m]
        pa = paired_adjusted_difference(a, b, x, x_mean=mu, x_mean_cov=mu_cov)
        anc = independent_adjusted_difference(a, x, b, x)
        sep = independent_adjusted_difference(a, x, b, x, x_mean=mu, x_mean_cov=mu_cov)
        cva = control_variate_mean(a, x, x_mean=mu, x_mean_cov=mu_cov)
        ps_est, ps_var = _post_stratified(a, runs["office"]["room"], b, runs["wing"]["room"])
        hq_est, hq_var = _post_stratified(a, heading, b, heading)
        d = b - a
        res = {
            "plain_paired": {
                "estimate": round(float(d.mean()), 5),
                "se": round(float(d.std(ddof=1) / math.sqrt(d.size)), 5),
                "pair_correlation": _r(np.corrcoef(a, b)[0, 1]),
            },
            "paired_control_variate": {
                "estimate": round(pa.estimate, 5),
                "se": round(pa.se, 5),
                "variance_ratio": _r(pa.variance_ratio),
                "r2_of_difference_on_x": _r(_r2(d, x)),
            },
            "as_independent_ancova": {
                "variance_ratio": _r(anc.variance_ratio),
                "r2_pooled_within": _r(_r2_within(a, b, x)),
            },
            "as_independent_separate_slopes": {"variance_ratio": _r(sep.variance_ratio)},
            "one_design_control_variate": {"variance_ratio": _r(cva.variance_ratio)},
            "as_independent_room_counts_cv_r2": _r(
                _room_counts_cv(np.concatenate([a - a.mean(), b - b.mean()]), np.vstack([room_counts, room_counts]))
            ),
            "post_stratified_first_room": {
                "estimate": round(ps_est, 5),
                "variance_ratio": _r(ps_var / _welch_var(a, b)),
                **_shift_vs_plain(a, runs["office"]["room"], b, runs["wing"]["room"], reps=args.reps // 4, rng=rng),
                "pairs_whose_first_room_differs": _r(np.mean(runs["office"]["room"] != runs["wing"]["room"])),
                "p_same_distribution": round(_chi2_same(runs["office"]["room"], runs["wing"]["room"]), 4),
            },
            "post_stratified_heading_quadrant": {
                "estimate": round(hq_est, 5),
                "variance_ratio": _r(hq_var / _welch_var(a, b)),
            },
        }
        if probes:
            tw, an, wt = probes["twin"][m], probes["anti"][m], probes["wing_twin"][m]
            r_twin, r_anti = np.corrcoef(a, tw)[0, 1], np.corrcoef(a, an)[0, 1]
            r_shared, r_unshared = np.corrcoef(a, b)[0, 1], np.corrcoef(a, wt)[0, 1]
            v_sh, v_un = np.var(b - a, ddof=1), np.var(wt - a, ddof=1)
            res["starts_share_of_variance"] = {
                "twin_correlation": _r(r_twin),
                "best_variance_ratio_any_pretreatment_covariate_independent": _r(1 - max(r_twin, 0.0)),
            }
            res["antithetic_noise"] = {
                "correlation": _r(r_anti),
                "variance_ratio_vs_independent_runs": _r(1 + r_anti),
                "variance_ratio_vs_same_starts_other_noise": _r((1 + r_anti) / (1 + r_twin)),
                "mean_shift": round(float(an.mean() - a.mean()), 5),
            }
            res["noise_pairing"] = {
                "pair_correlation_shared_noise": _r(r_shared),
                "pair_correlation_unshared_noise": _r(r_unshared),
                "variance_ratio_shared_vs_unshared": _r(v_sh / v_un),
            }
            null = paired_adjusted_difference(a, tw, x, x_mean=mu, x_mean_cov=mu_cov)
            res["known_difference_zero_office_vs_twin"] = {
                "estimate": round(null.estimate, 5),
                "se": round(null.se, 5),
                "z": _r(null.estimate / null.se),
                "plain": round(null.plain, 5),
                "plain_se": round(null.plain_se, 5),
            }
            res["bootstrap_paired_planted"] = _coverage_paired(
                a, tw, x, x.mean(axis=0), reps=args.reps, n=100, shift=0.02, slope=0.005, rng=rng
            )
        res["bootstrap_independent_planted"] = _coverage_independent(a, x, reps=args.reps, n=100, shift=0.02, rng=rng)
        out["outcomes"][m] = res
    return out


def _r2(y: np.ndarray, x: np.ndarray) -> float:
    xc = x - x.mean(axis=0)
    b, *_ = np.linalg.lstsq(xc, y - y.mean(), rcond=None)
    return float(1 - ((y - y.mean() - xc @ b) ** 2).sum() / ((y - y.mean()) ** 2).sum())


def _r2_within(a, b, x_a, x_b=None) -> float:
    x_b = x_a if x_b is None else x_b
    y = np.concatenate([a - a.mean(), b - b.mean()])
    x = np.vstack([x_a - x_a.mean(axis=0), x_b - x_b.mean(axis=0)])
    return _r2(y, x)


def _study(args, cache, shooter) -> dict:
    plan = load_plan(ROOT / "layouts" / "office.usda")
    ind = exit_study(plan, counts=[0, 1, 2], runs=args.study_runs, seed=args.seed, shooter=args.shooter)
    par = exit_study(plan, counts=[0, 1], runs=args.study_runs, seed=args.seed, shooter=args.shooter, paired=True)
    full = ind.variants[0]
    world = build_world(full.plan, cell=full.cell)
    grid = world[0]
    rooms, _ = label_rooms(grid)
    tag = f"{args.shooter}-s{args.seed}-n{args.study_runs}-{plan.fingerprint()[:8]}"
    sim = lambda v, seed: _simulate(v, seed=seed, runs=args.study_runs, shooter=shooter, base_grid=grid, rooms=rooms)
    t = time.perf_counter()
    runs, hit = _cached(cache, f"study-{tag}", lambda: {v.name: sim(v, ind.variant_seed(v.name)) for v in ind.variants})
    pruns, phit = _cached(cache, f"study_paired-{tag}", lambda: {v.name: sim(v, args.seed) for v in par.variants})
    sim_s = time.perf_counter() - t
    mean = covariate_mean(world, full.sim, n_runs=args.mean_runs)
    covs = {
        v.name: run_covariates(world, full.sim, seed=ind.variant_seed(v.name), n_runs=args.study_runs)
        for v in ind.variants
    }
    for v in ind.variants:
        assert np.array_equal(covs[v.name].episode_key, runs[v.name]["key"])
    pcov = run_covariates(world, full.sim, seed=args.seed, n_runs=args.study_runs)
    out: dict = {
        "runs_per_configuration": args.study_runs,
        "seed": args.seed,
        "configurations": len(ind.variants),
        "simulated_s": round(sim_s, 1),
        "from_cache": hit and phit,
        "independent": {},
        "paired": {},
    }
    rng = np.random.default_rng(args.seed + 1)
    names = [v.name for v in ind.variants]
    blocked = {v.name: v.blocked_exits for v in ind.variants}
    for m in OUTCOMES:
        rows = []
        for v in ind.variants[1:]:
            cols = BASE + [f"exit:{e}" for e in blocked[v.name]]
            a, b = runs[names[0]][m], runs[v.name][m]
            xa, xb = covs[names[0]].select(cols), covs[v.name].select(cols)
            mu, mu_cov = mean.select(cols)
            sep = independent_adjusted_difference(a, xa, b, xb, x_mean=mu, x_mean_cov=mu_cov)
            sep_base = independent_adjusted_difference(
                a, xa[:, :2], b, xb[:, :2], x_mean=mu[:2], x_mean_cov=mu_cov[:2, :2]
            )
            anc = independent_adjusted_difference(a, xa[:, :2], b, xb[:, :2])
            ps_est, ps_var = _post_stratified(a, runs[names[0]]["room"], b, runs[v.name]["room"])
            rows.append(
                {
                    "blocked": len(blocked[v.name]),
                    "name": v.name,
                    "plain": sep.plain,
                    "plain_se": sep.plain_se,
                    "separate_slopes": sep.variance_ratio,
                    "separate_slopes_no_exit_columns": sep_base.variance_ratio,
                    "ancova": anc.variance_ratio,
                    "post_stratified_first_room": ps_var / _welch_var(a, b),
                    "estimate": sep.estimate,
                    "ps_shift_z": (ps_est - sep.plain) / sep.plain_se,
                    "first_room_p_same": _chi2_same(runs[names[0]]["room"], runs[v.name]["room"]),
                }
            )
        out["independent"][m] = {
            "one_blocked": _summary([r for r in rows if r["blocked"] == 1]),
            "two_blocked": _summary([r for r in rows if r["blocked"] == 2]),
            "per_exit": {
                r["name"]: {
                    "plain": round(r["plain"], 5),
                    "adjusted": round(r["estimate"], 5),
                    "separate_slopes": _r(r["separate_slopes"]),
                }
                for r in rows
                if r["blocked"] == 1
            },
            "anova_error_variance_ratio": _r(
                1 - _r2_groups([runs[n][m] for n in names], [covs[n].select(BASE) for n in names])
            ),
            "first_room_differs_p_below_0_05": int(sum(r["first_room_p_same"] < 0.05 for r in rows)),
        }
        prow = {}
        for v in par.variants[1:]:
            cols = BASE + [f"exit:{e}" for e in v.blocked_exits]
            a, b = pruns[par.variants[0].name][m], pruns[v.name][m]
            x = pcov.select(cols)
            mu, mu_cov = mean.select(cols)
            r = paired_adjusted_difference(a, b, x, x_mean=mu, x_mean_cov=mu_cov)
            r_base = paired_adjusted_difference(a, b, x[:, :2], x_mean=mu[:2], x_mean_cov=mu_cov[:2, :2])
            prow[v.name] = {
                "plain": round(r.plain, 5),
                "adjusted": round(r.estimate, 5),
                "pair_correlation": _r(np.corrcoef(a, b)[0, 1]),
                "control_variate": _r(r.variance_ratio),
                "control_variate_no_exit_column": _r(r_base.variance_ratio),
                "beta_exit": round(r.beta[-1], 5),
                "paired_vs_independent_variance_ratio": _r(r.plain_se**2 / _welch_var(a, b)),
                "pairs_whose_first_room_differs": _r(
                    np.mean(pruns[par.variants[0].name]["room"] != pruns[v.name]["room"])
                ),
                **_shift_vs_plain(
                    a, pruns[par.variants[0].name]["room"], b, pruns[v.name]["room"], reps=args.reps // 4, rng=rng
                ),
                "post_stratified_first_room_vs_welch": _r(
                    _post_stratified(a, pruns[par.variants[0].name]["room"], b, pruns[v.name]["room"])[1]
                    / _welch_var(a, b)
                ),
            }
        vals = [p["control_variate"] for p in prow.values()]
        out["paired"][m] = {
            "per_exit": prow,
            "control_variate_mean_ratio": _r(np.mean(vals)),
            "paired_vs_independent_range": [
                _r(min(p["paired_vs_independent_variance_ratio"] for p in prow.values())),
                _r(max(p["paired_vs_independent_variance_ratio"] for p in prow.values())),
            ],
            "control_variate_range": [_r(min(vals)), _r(max(vals))],
            "no_exit_column_mean_ratio": _r(np.mean([p["control_variate_no_exit_column"] for p in prow.values()])),
        }
    return out


def _r2_groups(ys, xs) -> float:
    """Share of the pooled within-group variance that one common slope on ``x`` explains (the ANOVA's error)."""
    y = np.concatenate([v - v.mean() for v in ys])
    x = np.vstack([v - v.mean(axis=0) for v in xs])
    return _r2(y, x)


def _summary(rows: list[dict]) -> dict:
    out = {"comparisons": len(rows)}
    for key in ("separate_slopes", "separate_slopes_no_exit_columns", "ancova", "post_stratified_first_room"):
        vals = np.array([r[key] for r in rows])
        out[key] = {"mean": _r(vals.mean()), "min": _r(vals.min()), "max": _r(vals.max())}
    out["first_room_distribution_differs_p_below_0_05"] = int(sum(r["first_room_p_same"] < 0.05 for r in rows))
    z = np.array([r["ps_shift_z"] for r in rows])
    out["post_stratified_shift_from_plain_in_plain_se"] = {"mean": _r(z.mean()), "rms": _r(np.sqrt((z**2).mean()))}
    return out


def _headline(out: dict) -> dict:
    """The variance ratios docs/variance.md tabulates, technique by technique (harm, evacuation)."""
    w = out["wing_walls"]["outcomes"]
    pick = lambda f: {m: f(w[m]) for m in OUTCOMES}
    rows = {
        "wing_paired_control_variate": pick(lambda o: o["paired_control_variate"]["variance_ratio"]),
        "wing_as_independent_ancova": pick(lambda o: o["as_independent_ancova"]["variance_ratio"]),
        "wing_as_independent_separate_slopes": pick(lambda o: o["as_independent_separate_slopes"]["variance_ratio"]),
        "wing_post_stratified_first_room_biased": pick(lambda o: o["post_stratified_first_room"]["variance_ratio"]),
        "wing_post_stratified_heading": pick(lambda o: o["post_stratified_heading_quadrant"]["variance_ratio"]),
    }
    if "antithetic_noise" in w["harm"]:
        rows["wing_antithetic_vs_independent_runs"] = pick(
            lambda o: o["antithetic_noise"]["variance_ratio_vs_independent_runs"]
        )
        rows["wing_shared_vs_unshared_noise"] = pick(lambda o: o["noise_pairing"]["variance_ratio_shared_vs_unshared"])
        rows["wing_floor_any_pretreatment_covariate"] = pick(
            lambda o: o["starts_share_of_variance"]["best_variance_ratio_any_pretreatment_covariate_independent"]
        )
    if "exits_study" in out:
        e = out["exits_study"]
        ind, par = e["independent"], e["paired"]
        rows["exits_ancova_one_blocked_mean"] = {m: ind[m]["one_blocked"]["ancova"]["mean"] for m in OUTCOMES}
        rows["exits_ancova_two_blocked_mean"] = {m: ind[m]["two_blocked"]["ancova"]["mean"] for m in OUTCOMES}
        rows["exits_separate_slopes_with_exit_column_one_blocked_mean"] = {
            m: ind[m]["one_blocked"]["separate_slopes"]["mean"] for m in OUTCOMES
        }
        rows["exits_anova_error_variance"] = {m: ind[m]["anova_error_variance_ratio"] for m in OUTCOMES}
        rows["exits_post_stratified_first_room_one_blocked_mean"] = {
            m: ind[m]["one_blocked"]["post_stratified_first_room"]["mean"] for m in OUTCOMES
        }
        rows["exits_paired_control_variate_mean"] = {m: par[m]["control_variate_mean_ratio"] for m in OUTCOMES}
        rows["exits_paired_vs_independent_range"] = {m: par[m]["paired_vs_independent_range"] for m in OUTCOMES}
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=400, help="runs per design of the wing-wall comparison")
    ap.add_argument("--study-runs", type=int, default=100, help="runs per configuration of the exits study")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--mean-runs", type=int, default=4000, help="resets for the covariates' known mean")
    ap.add_argument("--reps", type=int, default=2000, help="bootstrap replications of the planted-shift checks")
    ap.add_argument("--shooter", default="ppo")
    ap.add_argument("--cache", type=Path, help="keep the simulated outcomes here (.npz) and reuse them")
    ap.add_argument("--skip-probes", action="store_true", help="no twin / antithetic / unshared-noise runs")
    ap.add_argument("--skip-study", action="store_true", help="the wing-wall comparison only")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    shooter = shooter_from_spec(args.shooter)
    out = {
        "benchmark": "variance reduction",
        "shooter": args.shooter,
        "preset": "default",
        "wing_walls": _wing(args, args.cache, shooter),
    }
    if not args.skip_study:
        out["exits_study"] = _study(args, args.cache, shooter)
    out["summary"] = _headline(out)
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
