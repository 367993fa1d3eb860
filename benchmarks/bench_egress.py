"""Egress without a shooter, side by side with JuPedSim: when are 50 %, 90 % and 100 % out?

Cases: the reference office (``layouts/office.usda``), two generated plans (fixed seeds), and
the 30 m x 20 m room with one 1 m door of issue 15's acceptance test; 100 occupants in each.
Every engine gets the same walkable geometry (the FloorPlan's shapely polygons: ``walkable``
plus each exit's opening through the exterior wall, which is the exit stage), the same start
points (spread by ``jupedsim.distribute_by_number``, 0.45 m apart and 0.3 m off walls, per run
seed), the same desired speeds (our per-occupant draws, 1.34 +- 0.26 m/s) and the same goal per
person (the exit nearest by walking distance from the start, which is what our occupants pick
with no threat known). Everyone starts at 0 s: pre-movement is switched off so the movement
models alone are compared.

Engines: ours (``SimConfig`` default with ``--shooter none`` semantics, ``awareness`` off,
``freeze_time`` 0; batched, all runs of a case in one call, compiled kernel warmed up first),
JuPedSim's CollisionFreeSpeedModel and AnticipationVelocityModel (their default parameters,
radius 0.2 m, dt 0.01 s). Per run cost is wall time per run of each engine measured in this run.

Prints JSON and writes it to ``docs/egress_bench.json``; draws ``docs/occupants_egress.png``
(evacuated over time, mean and SD band over runs, per case and engine).

    .venv/bin/pip install -e '.[jupedsim]'
    .venv/bin/python benchmarks/bench_egress.py [--runs 20] [--occupants 100] [--seed 0]
    .venv/bin/python benchmarks/bench_egress.py --replot docs/egress_bench.json   # the plot only

The JSON keeps every run's exit times (``exit_times_s``), so the plot can be redrawn without
running the engines. A JuPedSim run stops when nobody has got out for 30 s of simulated time
(agents deadlocked at a corner or door: ``runs_all_out`` counts the runs that got everyone out,
and a time is averaged over the runs that reached it, ``runs_reaching``).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FRACTIONS = (0.5, 0.9, 1.0)
TIME_CAP = 300.0
GRID_DT = 0.5  # s, the curves' time step
STALL_S = 30.0  # s of simulated time with nobody getting out that ends a JuPedSim run (a deadlock)
RADIUS = 0.2  # m, JuPedSim's default agent radius (both models)
APRON = 1.0  # m of floor outside each exit (the JuPedSim exit stage)
ROOM = {
    "asi_layout": 1,
    "name": "30 x 20 m room, one 1 m door",
    "units": "m",
    "footprint": {"outline": [[0, 0], [30, 0], [30, 20], [0, 20]]},
    "wall_thickness": {"exterior": 0.3, "interior": 0.15},
    "exits": [{"id": "entrance", "role": "main_entrance", "at": [30, 10], "width": 1.0}],
    "shooter_spawn": {"center": [3, 10], "size": [2, 2]},
    "occupants": {"count": 100},
}


def _cases(occupants: int):
    from asi_design.io.registry import load_plan
    from asi_design.io.yaml_plan import parse_plan
    from asi_design.world.generate import generate_plan

    plans = [
        ("office", load_plan(ROOT / "layouts" / "office.usda")),
        ("generated_101", generate_plan(101)),
        ("generated_202", generate_plan(202)),
        ("room_1m_door", parse_plan(ROOM)),
    ]
    return [(name, p.replace(occupant_count=occupants)) for name, p in plans]


def _geometry(plan):
    """The walkable polygon (the part connected to an exit), the geometry with every exit's
    opening through the exterior wall and an apron of :data:`APRON` m outside it, and per exit
    the stage polygon: its apron (JuPedSim removes an agent once it stands on it; an agent must be
    able to stand there, which a stage no deeper than the wall is not for the AVM's wall buffer)."""
    from asi_design.plan.geometry import opening_rectangle

    deep = [
        opening_rectangle(plan.outline.boundary, e.at, e.width, 2.0 * (plan.exterior_thickness + APRON))
        for e in plan.exits
    ]
    through = [d.difference(plan.inner_floor) for d in deep]
    walk = plan.walkable
    parts = list(getattr(walk, "geoms", [walk]))
    keep = [g for g in parts if any(g.buffer(0.05).intersects(t) for t in through)]
    walk = keep[0] if len(keep) == 1 else shapely.union_all(keep)
    geo = shapely.union_all(
        [walk]
        + [
            t.buffer(0.01, join_style="mitre").difference(plan.outline.difference(shapely.union_all(through)))
            for t in through
        ]
    )
    if geo.geom_type != "Polygon":
        geo = max(geo.geoms, key=lambda g: g.area)
    stages = [_outer_half(d, plan.outline) for d in deep]
    geo = shapely.union_all([geo] + stages)
    # JuPedSim routes on the polygon whatever an agent's width: a sliver no agent fits through
    # (generated plans leave 0.3 m between a wall's end and the exterior wall) would draw agents
    # into a jam for good, so passages narrower than two radii are closed (mitre joins keep
    # rectangles, the stages among them, exactly as they were)
    geo = geo.buffer(-RADIUS, join_style="mitre").buffer(RADIUS, join_style="mitre")
    if geo.geom_type != "Polygon":
        geo = max(geo.geoms, key=lambda g: g.area)
    if walk.geom_type != "Polygon":
        walk = max(walk.geoms, key=lambda g: g.area)
    return walk, geo, stages


def _outer_half(rect, outline):
    """The half of an opening's rectangle (centred on the facade) that lies outside: a convex stage."""
    from shapely.geometry import Polygon

    c = np.array(rect.exterior.coords[:4])
    e = [np.linalg.norm(c[(k + 1) % 4] - c[k]) for k in range(4)]
    k = int(np.argmin(e))  # a short side: parallel to the facade
    a, b, cc, d = c[k], c[(k + 1) % 4], c[(k + 2) % 4], c[(k + 3) % 4]  # short sides a-b and cc-d
    mid_ad, mid_bc = (a + d) / 2, (b + cc) / 2
    near_ab = Polygon([a, b, mid_bc, mid_ad])
    near_cd = Polygon([mid_ad, mid_bc, cc, d])
    return near_ab if near_ab.difference(outline).area > near_cd.difference(outline).area else near_cd


def _starts(walk, geo, grid, n: int, seed: int) -> np.ndarray:
    """``n`` start points on walkable cells, 0.45 m apart, 0.3 m off walls (JuPedSim's distribution)."""
    import jupedsim as jps  # optional extra: only this benchmark needs it

    pts = np.array(
        jps.distribute_by_number(
            polygon=walk,
            number_of_agents=n + 20,
            distance_to_agents=0.45,
            distance_to_polygon=0.3,
            seed=seed,
            max_iterations=20000,
        )
    )
    rc = grid.world_to_cell(pts)
    ok = grid.walkable[rc[:, 0], rc[:, 1]] & shapely.contains_xy(geo, pts[:, 0], pts[:, 1])
    pts = pts[ok][:n]
    if len(pts) < n:
        raise RuntimeError(f"only {len(pts)} of {n} start points fall on walkable cells")
    return pts


def _times_from(out_times, n: int) -> dict[str, float | None]:
    t = np.sort(np.asarray(out_times, float))
    res = {}
    for f in FRACTIONS:
        k = int(np.ceil(f * n))
        res[f"{int(100 * f)}"] = float(t[k - 1]) if len(t) >= k else None
    return res


def _curve(out_times, n: int, grid_t: np.ndarray) -> np.ndarray:
    t = np.sort(np.asarray(out_times, float))
    return np.searchsorted(t, grid_t, side="right") / n


def _ours(world, starts, seed: int, cfg):
    """All runs of a case in one batch: start points set per env, then step until everyone ended."""
    from asi_design.sim import Simulator
    from asi_design.world.grid import GOAL_HIDING

    R = len(starts)
    sim = Simulator(world, config=cfg, n_envs=R, seed=seed, max_episodes=R)
    sim.reset()
    speeds, goals = [], []
    grid, nav = world
    exits = np.flatnonzero(nav.goal_kind != GOAL_HIDING)  # exits and the entrance, not hiding places
    for i, pts in enumerate(starts):
        sim.set_occupants(i, pts)
        speeds.append(sim.occupants(i)["speed"].copy())
        rc = grid.world_to_cell(pts)
        goals.append(exits[np.argmin(nav.dist[exits][:, rc[:, 0], rc[:, 1]], axis=0)])
    recs = []
    actions = np.zeros(R, np.int64)
    t0 = time.perf_counter()
    while len(recs) < R:
        sim.step(actions)
        recs += sim.pop_records()
    cost = (time.perf_counter() - t0) / R
    recs.sort(key=lambda r: r.run_index)
    return [list(r.evacuation_times) for r in recs], speeds, goals, cost


def _jupedsim(model_name: str, geo, stages, pts, speeds, goals) -> tuple[list[float], float]:
    import jupedsim as jps  # optional extra: only this benchmark needs it

    t0 = time.perf_counter()
    if model_name == "CollisionFreeSpeedModel":
        model, params = jps.CollisionFreeSpeedModel(), jps.CollisionFreeSpeedModelAgentParameters
    else:
        model, params = jps.AnticipationVelocityModel(), jps.AnticipationVelocityModelAgentParameters
    sim = jps.Simulation(model=model, geometry=geo)
    route = {}
    for g in sorted({int(x) for x in goals}):
        stage = sim.add_exit_stage(stages[g])
        route[g] = (sim.add_journey(jps.JourneyDescription([stage])), stage)
    for (x, y), v, g in zip(pts, speeds, goals):
        jid, sid = route[int(g)]
        sim.add_agent(params(position=(float(x), float(y)), desired_speed=float(v), journey_id=jid, stage_id=sid))
    n = sim.agent_count()
    out: list[float] = []
    last = 0.0
    while sim.agent_count() > 0 and sim.elapsed_time() < TIME_CAP:
        sim.iterate(10)
        left = n - sim.agent_count() - len(out)
        if left:
            last = sim.elapsed_time()
            out += [last] * left
        elif sim.elapsed_time() - last > STALL_S:
            break  # nobody has got out for a long time: the rest are stuck (a deadlock at a corner or door)
    return out, time.perf_counter() - t0


def _stats(per_run: list[dict]) -> dict:
    out = {}
    for f in FRACTIONS:
        vals = [r[f"{int(100 * f)}"] for r in per_run]
        got = [v for v in vals if v is not None]
        out[f"{int(100 * f)}"] = {
            "mean": float(np.mean(got)) if got else None,
            "sd": float(np.std(got, ddof=1)) if len(got) > 1 else None,
            "runs_reaching": len(got),
        }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--occupants", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(ROOT / "docs" / "egress_bench.json"))
    ap.add_argument("--plot", default=str(ROOT / "docs" / "occupants_egress.png"))
    ap.add_argument("--replot", metavar="JSON", help="only redraw the plot from a JSON this benchmark wrote")
    args = ap.parse_args()
    if args.replot:
        result = json.loads(Path(args.replot).read_text())
        grid_t = np.arange(0.0, TIME_CAP + GRID_DT, GRID_DT)
        curves = {}
        for name, case in result["cases"].items():
            for eng, e in case["engines"].items():
                cur = np.array([_curve(t, result["occupants"], grid_t) for t in e["exit_times_s"]])
                curves[(name, eng)] = (cur.mean(axis=0), cur.std(axis=0))
        _plot(curves, result, grid_t, args.plot)
        return 0
    try:
        import jupedsim as jps  # optional extra: only this benchmark needs it
    except ImportError:
        print("bench_egress needs JuPedSim: pip install -e '.[jupedsim]'", file=sys.stderr)
        return 2
    import asi_design
    from asi_design.sim import SimConfig
    from asi_design.world.build import build_world

    cfg = SimConfig.preset(
        "default", shooter_present=False, awareness=False, freeze_time=0.0, time_cap=TIME_CAP, occupants=args.occupants
    )
    engines = ("asi-design", "CollisionFreeSpeedModel", "AnticipationVelocityModel")
    grid_t = np.arange(0.0, TIME_CAP + GRID_DT, GRID_DT)
    result = {
        "benchmark": "bench_egress",
        "version": asi_design.__version__,
        "jupedsim": jps.__version__,
        "python": platform.python_version(),
        "runs": args.runs,
        "occupants": args.occupants,
        "seed": args.seed,
        "config": cfg.to_dict(),
        "cases": {},
    }
    curves = {}
    t_all = time.perf_counter()
    for name, plan in _cases(args.occupants):
        world = build_world(plan)
        walk, geo, stages = _geometry(plan)
        starts = [_starts(walk, geo, world[0], args.occupants, args.seed * 1000 + k) for k in range(args.runs)]
        _ours(world, starts[:1], args.seed, cfg)  # warm-up: the compile is no part of a run's cost
        times, speeds, goals, cost = _ours(world, starts, args.seed, cfg)
        per = {"asi-design": [list(t) for t in times]}
        costs = {"asi-design": cost}
        for model in engines[1:]:
            per[model], cs = [], []
            for k in range(args.runs):
                out, c = _jupedsim(model, geo, stages, starts[k], speeds[k], goals[k])
                per[model].append(out)
                cs.append(c)
            costs[model] = float(np.mean(cs))
            print(f"{name}: {model} done ({costs[model]:.2f} s per run)", file=sys.stderr)
        case = {"plan": plan.name, "exits": [e.id for e in plan.exits], "engines": {}}
        for eng in engines:
            runs = [_times_from(t, args.occupants) for t in per[eng]]
            case["engines"][eng] = {
                "out_s": _stats(runs),
                "cost_per_run_s": costs[eng],
                "exit_times_s": [[round(x, 2) for x in t] for t in per[eng]],
                "evacuated_mean": float(np.mean([len(t) for t in per[eng]])),
                "runs_all_out": int(sum(len(t) == args.occupants for t in per[eng])),
            }
            cur = np.array([_curve(t, args.occupants, grid_t) for t in per[eng]])
            curves[(name, eng)] = (cur.mean(axis=0), cur.std(axis=0))
        lo, hi = {}, {}
        for f in ("50", "90", "100"):
            means = [case["engines"][m]["out_s"][f]["mean"] for m in engines[1:]]
            means = [v for v in means if v is not None]
            lo[f], hi[f] = (min(means), max(means)) if means else (None, None)
        ours = case["engines"]["asi-design"]["out_s"]
        case["within_jupedsim_range_15pct"] = {f: _within(ours[f]["mean"], lo[f], hi[f]) for f in ("50", "90", "100")}
        case["cost_ratio"] = {m: costs[m] / costs["asi-design"] for m in engines[1:]}
        result["cases"][name] = case
    result["wall_s"] = round(time.perf_counter() - t_all, 1)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    _plot(curves, result, grid_t, args.plot)
    print(json.dumps(result["cases"], indent=1))
    _table(result)
    return 0


def _within(ours, lo, hi) -> dict:
    """Is ``ours`` within ``[lo / 1.15, hi x 1.15]``, and if not, by how many percent outside?"""
    if ours is None or lo is None:
        return {"ours": ours, "range": None, "within": None, "off_by_pct": None}
    a, b = lo / 1.15, hi * 1.15
    off = ours / b - 1.0 if ours > b else (ours / a - 1.0 if ours < a else 0.0)
    return {"ours": ours, "range": [a, b], "within": a <= ours <= b, "off_by_pct": round(100 * off, 1)}


def _table(result) -> None:
    for name, case in result["cases"].items():
        print(f"\n{name} ({case['plan']})", file=sys.stderr)
        for eng, e in case["engines"].items():
            o = e["out_s"]
            cells = "  ".join(
                f"{f} %: {o[f]['mean']:.1f} +- {o[f]['sd']:.1f} s" if o[f]["mean"] is not None else f"{f} %: n/a"
                for f in ("50", "90", "100")
            )
            print(f"  {eng:<27}{cells}   {e['cost_per_run_s']:.3f} s/run", file=sys.stderr)


def _plot(curves, result, grid_t, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result["cases"])
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), sharey=True)
    colours = {"asi-design": "#c0392b", "CollisionFreeSpeedModel": "#2471a3", "AnticipationVelocityModel": "#229954"}
    for ax, name in zip(np.atleast_1d(axes), names):
        tmax = 0.0
        for eng, col in colours.items():
            m, s = curves[(name, eng)]
            ax.plot(grid_t, 100 * m, color=col, lw=1.6, label=eng)
            ax.fill_between(
                grid_t, np.clip(100 * (m - s), 0, 100), np.clip(100 * (m + s), 0, 100), color=col, alpha=0.15, lw=0
            )
            rising = np.flatnonzero(np.diff(m) > 0)  # where the last run's last person got out
            tmax = max(tmax, grid_t[rising[-1] + 1] if rising.size else 0.0)
        ax.set_xlim(0, min(grid_t[-1], tmax * 1.1 + 2))
        ax.set_title(result["cases"][name]["plan"], fontsize=9)
        ax.set_xlabel("time, s")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("evacuated, %")
    np.atleast_1d(axes)[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        f"No shooter, {result['occupants']} occupants, {result['runs']} runs each: mean and SD band", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
