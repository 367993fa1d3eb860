"""Rasterise + navigation fields: time per stage, growth with floor area, csgraph vs networkx.

    .venv/bin/python benchmarks/bench_raster.py [--quick] [--cell 0.25]
    .venv/bin/python benchmarks/bench_raster.py --memory      # peak memory per 1,000 m2 only

``--memory`` builds the world (``build_world``: raster, fields, building graph) of the 2,400,
10,000 and 40,000 m2 synthetic offices, each in a fresh process for a clean peak
(``ru_maxrss`` less the resident size once the plan is made), and prints the peak per 1,000 m2
beside :func:`asi_design.world.cost.estimate`'s figure (issue 32).

Prints one JSON object. Plans are synthetic double-loaded-corridor offices generated here (so
the figures do not depend on any layout file), plus ``layouts/office.yaml`` when it exists.
Target: reference office raster + all fields <= 1 s, 10,000 m2 <= 5 s.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import shapely

from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Spawn, Wall

ROOT = Path(__file__).resolve().parents[1]
BAR = 14.4  # rooms 6 m | corridor 2.4 m | rooms 6 m


def synthetic_office(width: float, depth: float, *, room_w: float = 5.0, m2_per_hiding: float = 800.0) -> FloorPlan:
    """Bars of rooms either side of a corridor, stacked in y, joined by a cross corridor at x = W/2."""
    nb = max(1, round(depth / BAR))
    h = depth / nb
    cx = width / 2
    walls, doors, exits, hiding = [], [], [], []
    n_room = 0
    n_rooms = nb * 2 * max(1, round(width / room_w))
    hiding_every = max(1, n_rooms // max(1, round(width * depth / m2_per_hiding)))
    for b in range(nb):
        yb = b * h
        yc = yb + h / 2
        if b:
            walls.append(Wall(path=((0, yb), (width, yb))))
            doors.append(Door(at=(cx, yb), width=2.4))
        for y in (yc - 1.2, yc + 1.2):
            walls.append(Wall(path=((0, y), (width, y))))
            doors.append(Door(at=(cx, y), width=2.4))
        for side in (0, 1):
            y0, y1 = (yb, yc - 1.2) if side == 0 else (yc + 1.2, yb + h)
            ydoor = y1 if side == 0 else y0
            xs = list(_room_edges(0.0, cx - 1.2, room_w)) + list(_room_edges(cx + 1.2, width, room_w))
            for x in xs:
                if 0 < x < width:
                    walls.append(Wall(path=((x, y0), (x, y1))))
            for a, bnd in zip(xs[:-1], xs[1:]):
                if bnd - a < 1.0 or (a < cx < bnd):
                    continue
                doors.append(Door(at=((a + bnd) / 2, ydoor), width=0.9))
                n_room += 1
                if n_room % hiding_every == hiding_every // 2:
                    hiding.append(
                        HidingPlace(
                            id=f"hide-{len(hiding) + 1}",
                            area=shapely.box(a + 0.3, y0 + 0.3, bnd - 0.3, y1 - 0.3),
                            capacity=20,
                        )
                    )
        exits.append(
            Exit(
                id="entrance" if b == 0 else f"exit-w{b}",
                role=MAIN_ENTRANCE if b == 0 else "exit",
                at=(0, yc),
                width=2.0,
            )
        )
        exits.append(Exit(id=f"exit-e{b}", at=(width, yc), width=1.2))
    exits.append(Exit(id="exit-s", at=(cx, 0), width=1.2))
    exits.append(Exit(id="exit-n", at=(cx, depth), width=1.2))
    return FloorPlan(
        name=f"synthetic {width:g} x {depth:g} m",
        outline=shapely.box(0, 0, width, depth),
        walls=tuple(walls),
        doors=tuple(doors),
        exits=tuple(exits),
        hiding_places=tuple(hiding),
        shooter_spawn=Spawn(center=(2.5, h / 2)),
    )


def _room_edges(a: float, b: float, room_w: float) -> list[float]:
    n = max(1, round((b - a) / room_w))
    return [a + (b - a) * k / n for k in range(n + 1)]


def _best(fn, repeat: int):
    best, out = math.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def measure(plan: FloorPlan, *, cell: float, repeat: int, naive: bool) -> dict:
    from asi_design.world.navigation import compute_fields, goal_cells, walk_csr, walk_graph
    from asi_design.world.raster import rasterize

    # Derived geometry is cached on the plan; time it apart from the cell work.
    def geometry():
        p = plan.replace()  # a copy has none of the cached derived geometry
        return p.walkable, p.exterior_walls, p.door_openings

    t_geom, _ = _best(geometry, 1)
    _ = plan.interior_walls, plan.exterior_walls, plan.inner_floor
    t_raster, grid = _best(lambda: rasterize(plan, cell=cell), repeat)
    t_graph, wg = _best(lambda: walk_csr(grid), repeat)
    t_solve, nav = _best(lambda: compute_fields(grid, wg), repeat)
    fresh = plan.replace()
    t_total, _ = _best(lambda: compute_fields(rasterize(fresh, cell=cell)), 1)  # geometry included
    row = {
        "plan": plan.name,
        "area_m2": round(plan.area, 1),
        "cells": grid.nx * grid.ny,
        "nodes": wg.n_nodes,
        "edges": int(wg.matrix.nnz // 2),
        "goals": len(nav.goal_names),
        "geometry_s": round(t_geom, 4),
        "raster_s": round(t_raster, 4),
        "graph_s": round(t_graph, 4),
        "solve_s": round(t_solve, 4),
        "total_cold_s": round(t_total, 4),
    }
    if naive:
        import networkx as nx

        t_nxg, g = _best(lambda: walk_graph(grid, wg), 1)
        _, _, cells = goal_cells(grid)
        srcs = [[divmod(int(k), grid.nx) for k in gc] for gc in cells]

        def per_goal():
            return [nx.multi_source_dijkstra_path_length(g, set(s)) for s in srcs if s]

        t_nx, res = _best(per_goal, 1)
        # Same numbers both ways (the point of the comparison).
        flat = nav.dist.reshape(len(nav.goal_names), -1)
        worst = 0.0
        for gi, d in enumerate(res):
            for (r, c), v in list(d.items())[::97]:
                worst = max(worst, abs(float(flat[gi, r * grid.nx + c]) - v))
        row.update(
            {
                "nx_graph_build_s": round(t_nxg, 4),
                "nx_dijkstra_all_goals_s": round(t_nx, 4),
                "csgraph_all_goals_s": round(t_solve, 4),
                "nx_over_csgraph": round(t_nx / t_solve, 1),
                "nx_pipeline_over_csr_pipeline": round((t_nxg + t_nx) / (t_graph + t_solve), 1),
                "max_abs_diff_m": round(worst, 5),
            }
        )
    return row


MEMORY_SIZES = ((60, 40), (125, 80), (250, 160))  # 2,400, 10,000 and 40,000 m2


def _peak_child(width: float, depth: float, cell: float) -> dict:
    """In a fresh process: the peak memory ``build_world`` adds for one synthetic office."""
    import resource

    from asi_design.world.build import build_world
    from asi_design.world.cost import estimate

    plan = synthetic_office(width, depth)
    _ = plan.inner_floor
    with open("/proc/self/status") as f:
        base = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmRSS"))
    t = time.perf_counter()
    grid, nav = build_world(plan, cell=cell)
    seconds = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - base
    est = estimate(plan, cell=cell)
    return {
        "plan": plan.name,
        "area_m2": round(plan.area, 1),
        "cells": grid.nx * grid.ny,
        "goals": len(nav.goal_names),
        "build_world_s": round(seconds, 2),
        "peak_mb": round(peak / 2**20, 1),
        "peak_mb_per_1000_m2": round(peak / 2**20 / (plan.area / 1000), 2),
        "estimate_mb": round(est.total / 2**20, 1),
        "estimate_over_measured": round(est.total / peak, 3),
    }


def memory(cell: float) -> list[dict]:
    """:func:`_peak_child` for each of :data:`MEMORY_SIZES`, one fresh process each."""
    import subprocess

    rows = []
    for w, d in MEMORY_SIZES:
        out = subprocess.run(
            [sys.executable, __file__, "--peak-child", f"{w},{d}", "--cell", str(cell)],
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(out.stdout))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", type=float, default=0.25)
    ap.add_argument("--quick", action="store_true", help="one repeat, two sizes, no networkx baseline")
    ap.add_argument("--memory", action="store_true", help="only the peak memory per 1,000 m2 (three sizes)")
    ap.add_argument("--peak-child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.peak_child:
        w, d = (float(v) for v in args.peak_child.split(","))
        print(json.dumps(_peak_child(w, d, args.cell)))
        return 0
    if args.memory:
        print(json.dumps({"cell_m": args.cell, "memory": memory(args.cell)}, indent=1))
        return 0
    repeat = 1 if args.quick else 3
    out: dict = {"python": sys.version.split()[0], "machine": platform.machine(), "cell_m": args.cell}
    out["office_2400"] = measure(synthetic_office(60, 40), cell=args.cell, repeat=repeat, naive=not args.quick)
    out["plan_10000"] = measure(synthetic_office(125, 80), cell=args.cell, repeat=repeat, naive=not args.quick)
    sizes = [(30, 20), (60, 40), (90, 60), (125, 80), (180, 110)] if not args.quick else [(30, 20), (60, 40)]
    out["scaling"] = [measure(synthetic_office(w, d), cell=args.cell, repeat=1, naive=False) for w, d in sizes]
    office = ROOT / "layouts" / "office.yaml"
    if office.exists():
        from asi_design.io.registry import load_plan

        out["layouts_office"] = measure(load_plan(office), cell=args.cell, repeat=repeat, naive=not args.quick)
    t = out["office_2400"]
    out["targets"] = {
        "office_raster_plus_fields_s": round(t["raster_s"] + t["graph_s"] + t["solve_s"], 4),
        "office_target_s": 1.0,
        "plan_10000_raster_plus_fields_s": round(
            out["plan_10000"]["raster_s"] + out["plan_10000"]["graph_s"] + out["plan_10000"]["solve_s"], 4
        ),
        "plan_10000_target_s": 5.0,
    }
    if not args.quick:
        out["memory"] = memory(args.cell)
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
