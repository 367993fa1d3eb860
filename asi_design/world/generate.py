"""Procedural office floor plans, so the shooter trains on many buildings and is judged on new ones.

An office here is a union of *bars*: rectangles with a corridor down the middle and rooms on
both sides (a double-loaded corridor, the commonest office plan). Rectangular, L, T, U and
courtyard footprints are compositions of bars; corridors meet where bars meet. Rooms open onto
the corridor through one door each; exits sit at corridor ends and in rooms on the facade; the
entrance opens into a lobby bay whose corridor wall is left out. Every plan passes
:func:`asi_design.plan.checks.check_plan` (the generator retries until it does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from asi_design.core.errors import AsiDesignError
from asi_design.core.registry import suggest
from asi_design.plan.checks import check_plan
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Obstacle, Spawn, Wall

__all__ = ["SHAPES", "GeneratorConfig", "generate_plan", "generate_plans"]

SHAPES = ("rect", "L", "T", "U", "courtyard")
_IBC_M2_PER_PERSON = 13.94


@dataclass(frozen=True, kw_only=True)
class GeneratorConfig:
    """Ranges the generator samples from; defaults span small branch offices to large floors."""

    shapes: tuple[str, ...] = SHAPES
    bar_length: tuple[float, float] = (24.0, 80.0)
    room_depth: tuple[float, float] = (4.5, 7.0)
    corridor_width: tuple[float, float] = (1.8, 3.0)
    room_width: tuple[float, float] = (3.5, 8.0)
    exits: tuple[int, int] = (2, 8)
    hiding_places: tuple[int, int] = (1, 4)
    occupants: tuple[int, int] = (20, 200)
    m2_per_occupant: tuple[float, float] = (14.0, 40.0)  # density; IBC's limit for offices is 13.94
    exterior_thickness: float = 0.3
    interior_thickness: float = 0.15
    counters: tuple[int, int] = (0, 0)  # long see-through furniture (counters, table rows), the lobby's first
    max_tries: int = 20


@dataclass(frozen=True)
class _Bar:
    rect: Polygon
    corridor: Polygon
    horizontal: bool


def generate_plan(seed: int, *, config: GeneratorConfig = GeneratorConfig(), shape: str | None = None) -> FloorPlan:
    """One valid office plan; the same seed always gives the same plan."""
    if shape is not None and shape not in SHAPES:
        raise AsiDesignError(f"unknown footprint shape {shape!r}{suggest(shape, list(SHAPES))}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0xA51]))
    last = ""
    for _ in range(config.max_tries):
        plan = _try_plan(rng, config, shape or str(rng.choice(config.shapes)), seed)
        if plan is None:
            continue
        errors = [i for i in check_plan(plan) if i.level == "error"]
        if not errors:
            return plan
        last = f"{errors[0].where}: {errors[0].message}"
    raise AsiDesignError(f"generator could not make a valid plan for seed {seed} ({last or 'no layout fitted'})")


def generate_plans(
    n: int, *, seed: int = 0, config: GeneratorConfig = GeneratorConfig(), n_jobs: int = 1
) -> list[FloorPlan]:
    """``n`` plans with seeds ``seed .. seed + n - 1``; ``n_jobs=-1`` uses every core.

    Each plan depends only on its seed, so the result is the same for any ``n_jobs``.
    """
    if n_jobs == 1 or n < 8:
        return [generate_plan(seed + i, config=config) for i in range(n)]

    chunks = [list(range(seed + k, seed + n, max(1, min(n, 8)))) for k in range(min(n, 8))]
    from joblib import Parallel, delayed  # a process pool: 0.2 s of imports every command would pay

    parts = Parallel(n_jobs=n_jobs)(delayed(_chunk)(c, config) for c in chunks)
    by_seed = {s: p for part in parts for s, p in part}
    return [by_seed[seed + i] for i in range(n)]


def _chunk(seeds: list[int], config: GeneratorConfig) -> list[tuple[int, FloorPlan]]:
    return [(s, generate_plan(s, config=config)) for s in seeds]


# ---------------------------------------------------------------------- footprint
def _bars(rng: np.random.Generator, cfg: GeneratorConfig, shape: str) -> list[_Bar]:
    rd = float(rng.uniform(*cfg.room_depth))
    cw = float(rng.uniform(*cfg.corridor_width))
    depth = 2 * rd + cw
    L = lambda: float(rng.uniform(*cfg.bar_length))

    def hbar(x0, y0, length):
        return _Bar(box(x0, y0, x0 + length, y0 + depth), box(x0, y0 + rd, x0 + length, y0 + rd + cw), True)

    def vbar(x0, y0, length):
        return _Bar(box(x0, y0, x0 + depth, y0 + length), box(x0 + rd, y0, x0 + rd + cw, y0 + length), False)

    if shape == "rect":
        return [hbar(0, 0, L())]
    if shape == "L":
        w, h = L(), max(L(), depth * 2)
        return [hbar(0, 0, w), vbar(0, 0, h)]
    if shape == "T":
        w, h = max(L(), depth * 2.5), max(L() * 0.8, depth * 2)
        xm = round(w / 2 - depth / 2, 1)
        return [hbar(0, h - depth, w), vbar(xm, 0, h)]
    if shape == "U":
        w, h = max(L(), depth * 3), max(L() * 0.8, depth * 2)
        return [hbar(0, 0, w), vbar(0, 0, h), vbar(w - depth, 0, h)]
    # courtyard: a ring of four bars around an open yard
    w, h = max(L(), depth * 3 + 6), max(L() * 0.8, depth * 2 + 6)
    return [hbar(0, 0, w), hbar(0, h - depth, w), vbar(0, 0, h), vbar(w - depth, 0, h)]


def _try_plan(rng: np.random.Generator, cfg: GeneratorConfig, shape: str, seed: int) -> FloorPlan | None:
    bars = _bars(rng, cfg, shape)
    outline = shapely.union_all([b.rect for b in bars])
    if outline.geom_type != "Polygon":
        return None
    outline = shapely.set_precision(outline, 1e-6).normalize()
    te, ti = cfg.exterior_thickness, cfg.interior_thickness
    inner = outline.buffer(-te, join_style="mitre")
    corridors = shapely.union_all([b.corridor for b in bars]).intersection(inner)

    # Rooms: each bar's room strips cut by partitions at random spacing; partitions stay out of
    # other bars (junction squares) so every room keeps a stretch of corridor wall.
    rooms: list[Polygon] = []
    partitions: list[LineString] = []
    for i, bar in enumerate(bars):
        others = shapely.union_all([b.rect for j, b in enumerate(bars) if j != i]) if len(bars) > 1 else Polygon()
        strips = bar.rect.difference(bar.corridor).difference(others).intersection(inner)
        for strip in getattr(strips, "geoms", [strips]):
            if strip.is_empty or strip.area < 4:
                continue
            x0, y0, x1, y1 = strip.bounds
            lo, hi = (x0, x1) if bar.horizontal else (y0, y1)
            cuts = [lo]
            while hi - cuts[-1] > cfg.room_width[1]:
                cuts.append(cuts[-1] + float(rng.uniform(*cfg.room_width)))
            if hi - cuts[-1] < cfg.room_width[0] and len(cuts) > 1:
                cuts.pop()
            cuts.append(hi)
            for a, b in zip(cuts, cuts[1:]):
                cell = box(a, y0, b, y1) if bar.horizontal else box(x0, a, x1, b)
                rooms.append(cell.intersection(strip))
            for c in cuts[1:-1]:
                line = LineString([(c, y0), (c, y1)]) if bar.horizontal else LineString([(x0, c), (x1, c)])
                partitions.append(line)
    # Junction squares (where bars overlap) belong to no bar's strips: the corridors crossing
    # there cut them into rooms of their own, each bounded by corridor walls.
    for i in range(len(bars)):
        for j in range(i + 1, len(bars)):
            junction = bars[i].rect.intersection(bars[j].rect).difference(corridors).intersection(inner)
            rooms.extend(g for g in getattr(junction, "geoms", [junction]) if g.geom_type == "Polygon")
    rooms = [r for r in rooms if r.geom_type == "Polygon" and r.area > 6]
    if len(rooms) < 3:
        return None

    # Entrance: a lobby bay on the facade whose corridor wall is left open.
    facade_rooms = [
        r for r in rooms if r.exterior.intersection(inner.exterior.buffer(0.01)).length > 3.5 and min(_dims(r)) >= 4.4
    ]
    if not facade_rooms:
        return None
    lobby = facade_rooms[int(rng.integers(len(facade_rooms)))]
    entrance_at, inward = _facade_point(lobby, inner, outline)
    if entrance_at is None:
        return None
    corridor_walls = corridors.boundary.difference(inner.exterior.buffer(te + 0.01))
    corridor_walls = corridor_walls.difference(lobby.buffer(0.05).intersection(corridors.buffer(0.2)))
    walls = [Wall(path=tuple(ln.coords)) for ln in _line_parts(corridor_walls) if ln.length > 0.3]
    walls += [Wall(path=tuple(p.coords)) for p in partitions]

    # One door per room onto the corridor: the longest stretch of corridor wall it touches.
    doors: list[Door] = []
    for r in rooms:
        if r is lobby:
            continue
        # Rooms are bar strips minus the corridor, so the stretch they share with it is the wall's centre line.
        pieces = [ln for ln in _line_parts(r.exterior.intersection(corridors.buffer(0.05))) if ln.length >= 1.5]
        if not pieces:
            return None
        mid = max(pieces, key=lambda ln: ln.length).interpolate(0.5, normalized=True)
        doors.append(Door(at=(round(mid.x, 3), round(mid.y, 3)), width=round(float(rng.uniform(0.9, 1.2)), 2)))

    # Exits: corridor ends on the facade first, then facade rooms.
    cands = [
        _end_point(ln, outline)
        for ln in _line_parts(corridors.boundary.intersection(inner.exterior.buffer(0.02)))
        if ln.length > 1.0
    ]
    cands = [c for c in cands if c is not None]
    room_cands = [r for r in facade_rooms if r is not lobby]
    rng.shuffle(room_cands)
    for r in room_cands:
        p, _ = _facade_point(r, inner, outline)
        if p is not None:
            cands.append(p)
    cands = [c for c in cands if Point(c).distance(Point(entrance_at)) > 5.0]
    n_exits = int(rng.integers(cfg.exits[0], cfg.exits[1] + 1))
    chosen: list[tuple[float, float]] = []
    for c in cands:
        if len(chosen) >= n_exits:
            break
        if all(math.dist(c, o) > 4.0 for o in chosen):
            chosen.append(c)
    if len(chosen) < cfg.exits[0]:
        return None
    exits = [Exit(id="entrance", role=MAIN_ENTRANCE, at=entrance_at, width=round(float(rng.uniform(1.8, 2.4)), 2))]
    exits += [
        Exit(id=f"exit-{k + 1}", at=c, width=round(float(rng.uniform(0.9, 1.6)), 2)) for k, c in enumerate(chosen)
    ]

    # Hiding places: whole rooms away from the lobby, shrunk off the walls.
    spare = [r for r in rooms if r is not lobby and 8 <= r.area <= 80]
    rng.shuffle(spare)
    hides = []
    for k, r in enumerate(spare[: int(rng.integers(cfg.hiding_places[0], cfg.hiding_places[1] + 1))]):
        area = r.buffer(-0.3, join_style="mitre")
        if area.geom_type == "Polygon" and area.area > 3:
            area = shapely.set_precision(area, 0.001)
            hides.append(HidingPlace(id=f"hide-{k + 1}", area=area, capacity=max(4, int(area.area / 0.6))))

    # A few desks that hide nobody (they do not block sight).
    obstacles = []
    for r in [r for r in rooms if r is not lobby][: int(rng.integers(0, 6))]:
        c = r.centroid
        if r.buffer(-1.0).contains(box(c.x - 0.8, c.y - 0.4, c.x + 0.8, c.y + 0.4)):
            obstacles.append(
                Obstacle(area=box(c.x - 0.8, c.y - 0.4, c.x + 0.8, c.y + 0.4), blocks_sight=False, kind="desk")
            )

    if cfg.counters[1] > 0:
        obstacles += _counters(rng, cfg, lobby, rooms, obstacles, hides)

    # The spawn square sits just inside the entrance, slid along the facade until it fits the lobby.
    ex, ey = inward
    spawn = None
    for shift in (0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0):
        cx = entrance_at[0] + ex * (te + 2.2) - ey * shift
        cy = entrance_at[1] + ey * (te + 2.2) + ex * shift
        cand = Spawn(center=(round(cx, 3), round(cy, 3)), size=(4.0, 4.0))
        if lobby.buffer(-ti).contains(cand.polygon):
            spawn = cand
            break
    if spawn is None:
        return None
    limit = int(outline.area / _IBC_M2_PER_PERSON)
    occ_hi = max(1, min(cfg.occupants[1], limit))
    density_count = int(outline.area / float(rng.uniform(*cfg.m2_per_occupant)))
    return FloorPlan(
        name=f"generated office {seed} ({shape})",
        outline=outline,
        exterior_thickness=te,
        interior_thickness=ti,
        walls=tuple(walls),
        doors=tuple(doors),
        exits=tuple(exits),
        hiding_places=tuple(hides),
        obstacles=tuple(obstacles),
        shooter_spawn=spawn,
        occupant_count=int(np.clip(density_count, min(cfg.occupants[0], occ_hi), occ_hi)),
        provenance=(f"asi_design.generate seed={seed} shape={shape}",),
    )


# ---------------------------------------------------------------------- geometry helpers
def _dims(r: Polygon) -> tuple[float, float]:
    x0, y0, x1, y1 = r.bounds
    return (x1 - x0, y1 - y0)


def _line_parts(g) -> list[LineString]:
    if g.is_empty:
        return []
    if g.geom_type == "LineString":
        return [g]
    if g.geom_type == "MultiLineString":
        merged = shapely.line_merge(g)
        return list(getattr(merged, "geoms", [merged]))
    if hasattr(g, "geoms"):
        return [ln for part in g.geoms for ln in _line_parts(part)]
    return []


def _facade_point(room: Polygon, inner, outline) -> tuple[tuple[float, float] | None, tuple[float, float]]:
    """Middle of the room's longest facade wall, on the outline, and the unit vector pointing inside."""
    touching = [ln for ln in _line_parts(room.exterior.intersection(inner.exterior.buffer(0.01))) if ln.length > 3.0]
    if not touching:
        return None, (0.0, 0.0)
    seg = max(touching, key=lambda ln: ln.length)
    mid = seg.interpolate(0.5, normalized=True)
    on = outline.exterior.interpolate(outline.exterior.project(mid))
    dx, dy = mid.x - on.x, mid.y - on.y
    n = math.hypot(dx, dy) or 1.0
    return (round(on.x, 3), round(on.y, 3)), (dx / n, dy / n)


def _end_point(ln: LineString, outline: Polygon) -> tuple[float, float] | None:
    mid = ln.interpolate(0.5, normalized=True)
    on = outline.exterior.interpolate(outline.exterior.project(mid))
    if on.distance(mid) > 1.0:
        return None
    return (round(on.x, 3), round(on.y, 3))


def _counters(rng, cfg: GeneratorConfig, lobby, rooms, obstacles, hides) -> list[Obstacle]:
    """Counters and rows of tables, 3-8 m long: they block walking and not sight, so a shooter sees
    people it must walk around them to reach (the hand-drawn clinic's reception, the library's
    reading tables). The lobby gets the first; each keeps 1.2 m clear of the room's walls."""
    big = [r for r in rooms if r is not lobby and r.area >= 25.0]
    rng.shuffle(big)
    out: list[Obstacle] = []
    taken = [o.area for o in obstacles] + [h.area for h in hides]
    for r in [lobby, *big][: int(rng.integers(cfg.counters[0], cfg.counters[1] + 1))]:
        x0, y0, x1, y1 = r.bounds
        along_x = (x1 - x0) >= (y1 - y0)
        span = (x1 - x0) if along_x else (y1 - y0)
        length = min(float(rng.uniform(3.0, 8.0)), span - 2.6)
        depth = float(rng.uniform(0.6, 1.2))
        c = r.centroid
        shift = float(rng.uniform(-0.25, 0.25)) * ((y1 - y0) if along_x else (x1 - x0))
        cx, cy = (c.x, c.y + shift) if along_x else (c.x + shift, c.y)
        hx, hy = (length / 2, depth / 2) if along_x else (depth / 2, length / 2)
        area = box(cx - hx, cy - hy, cx + hx, cy + hy)
        if length < 3.0 or not r.buffer(-1.2).contains(area) or any(area.intersects(t) for t in taken):
            continue
        area = shapely.set_precision(area, 0.001)
        out.append(Obstacle(area=area, blocks_sight=False, kind="counter"))
        taken.append(area)
    return out
