"""Contract checkers for plugin authors: one call checks a design element, shooter, loader or metric.

As Gymnasium's ``check_env`` does for an environment, each checker drives the object the way
asi-design will and raises a :class:`ContractError` (an ``AssertionError``, so pytest shows it as
a failed test; usable without pytest too) whose message says which promise broke and what to fix:

* :func:`check_element`: an :class:`~asi_design.elements.ElementType`, built on a small reference
  plan (:func:`reference_plan`) with its defaults and with random valid parameters: flags that the
  rasterised grid does not show (timed ones from their ``active_after``), out-of-range values
  that are accepted, results that change between two identical builds, geometry outside the
  building (:class:`ElementCheckError`).
* :func:`check_shooter`: a shooter policy (an object with ``act(obs, state)`` or a factory making
  one), run in the simulator: one integer action 0..4 per env, the same actions for the same
  seed, nothing carried from one episode into the next, the same episode with 1 env or several
  (:class:`ShooterCheckError`).
* :func:`check_loader`: an :class:`~asi_design.io.Loader`: a valid file reads as a plan that
  passes the design check, garbled files raise :class:`~asi_design.core.errors.PlanError` naming
  the file, and with a writer read -> write -> read gives the same plan (:class:`LoaderCheckError`).
* :func:`check_metric`: a :class:`~asi_design.runs.metrics.Metric`, computed on real runs and on
  a run with no occupants: a number (finite, >= 0 when declared ``nonnegative``), the same each
  time (:class:`MetricCheckError`).

In a plugin's tests, one line per object (``examples/plugin_bollards/tests`` does it for its element);
the built-ins pass, each in a second or two:

>>> from asi_design.elements import ELEMENT_TYPES
>>> from asi_design.io.yaml_plan import LOADER
>>> from asi_design.runs.metrics import METRICS
>>> from asi_design.shooters import GreedyShooter
>>> check_element(ELEMENT_TYPES.get("wing_wall"), samples=2)
>>> check_shooter(GreedyShooter)  # the class: every run of the check starts from a fresh one
>>> check_loader(LOADER, "layouts/office.yaml")  # a writer: the round trip is checked too
>>> check_metric(METRICS.get("exposure_s"))

A broken one fails with what to fix:

>>> class Stubborn:
...     def act(self, obs, state):
...         return 7
>>> check_shooter(Stubborn)
Traceback (most recent call last):
...
asi_design.testing.ShooterCheckError: shooter Stubborn: act() returned a scalar (7) (episode 0, step 0); \
return one action per env (row of obs): a numpy integer array of shape (3,), values 0..4
"""

from __future__ import annotations

import math
import numbers
import tempfile
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point

from asi_design.core.defaults import CELL
from asi_design.core.errors import PlanError, PluginError
from asi_design.elements.apply import apply_element, apply_elements
from asi_design.elements.types import ElementType, Param
from asi_design.io.registry import Loader
from asi_design.plan.diff import plan_differences
from asi_design.plan.floorplan import MAIN_ENTRANCE, Door, Exit, FloorPlan, HidingPlace, Spawn, Wall
from asi_design.runs.metrics import BUILTIN_COLUMNS, Metric, RunContext
from asi_design.shooters.scripted import GreedyShooter
from asi_design.sim.config import ACTION_NAMES, N_ACTIONS, SimConfig
from asi_design.sim.records import EpisodeRecord
from asi_design.sim.simulator import Simulator, run_episodes
from asi_design.world.build import build_world
from asi_design.world.check import design_check
from asi_design.world.raster import GridFrame, cells_touched, rasterize

__all__ = [
    "ContractError",
    "ElementCheckError",
    "LoaderCheckError",
    "MetricCheckError",
    "ShooterCheckError",
    "check_element",
    "check_loader",
    "check_metric",
    "check_shooter",
    "invalid_values",
    "reference_plan",
    "sample_params",
]

_LAYERS = ("blocks_shooter", "blocks_occupants", "blocks_sight")


class ContractError(AssertionError):
    """A plugin object breaks the contract of its extension point; the message says what to fix."""


class ElementCheckError(ContractError):
    """An element breaks the element contract; the message says which promise and with what."""


class ShooterCheckError(ContractError):
    """A shooter policy breaks the shooter contract (:func:`check_shooter`)."""


class LoaderCheckError(ContractError):
    """A floor-plan loader breaks the loader contract (:func:`check_loader`)."""


class MetricCheckError(ContractError):
    """A metric breaks the metric contract (:func:`check_metric`)."""


def reference_plan() -> FloorPlan:
    """A 24 x 14 m office: a 2 m corridor along y = 6 between two rows of rooms, three exits.

    Rooms south (y < 5) and north (y > 7) of the corridor, split at x = 12, each with a door on
    the corridor. ``hide-1`` is the walled north-east room; ``hide-2`` an unwalled area in the
    south-west room. Entrance at the west end of the corridor, exits at the east end and south.
    """
    box = shapely.box
    return FloorPlan(
        name="element check reference",
        outline=box(0, 0, 24, 14),
        walls=(
            Wall(path=((0, 5), (24, 5))),
            Wall(path=((0, 7), (24, 7))),
            Wall(path=((12, 0), (12, 5))),
            Wall(path=((12, 7), (12, 14))),
        ),
        doors=tuple(Door(at=xy, width=1.0) for xy in ((6, 5), (18, 5), (6, 7), (18, 7))),
        exits=(
            Exit(id="entrance", role=MAIN_ENTRANCE, at=(0, 6), width=1.8),
            Exit(id="exit-1", at=(24, 6), width=1.8),
            Exit(id="exit-2", at=(6, 0), width=1.0),
        ),
        hiding_places=(
            HidingPlace(id="hide-1", area=box(12.075, 7.075, 23.7, 13.7), capacity=20),
            HidingPlace(id="hide-2", area=box(2, 1, 5, 3), capacity=6),
        ),
        shooter_spawn=Spawn(center=(2.0, 6.0), size=(3.0, 1.6)),
        occupant_count=30,
    )


# ---------------------------------------------------------------------- parameter values
def sample_params(
    etype: ElementType,
    plan: FloorPlan,
    rng: np.random.Generator,
    *,
    randomise: bool = True,
    given: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Valid parameters for ``etype`` on ``plan``: defaults (``randomise=False``) or random values.

    Required parameters always get a value drawn to fit the plan (a point on free floor, an
    existing hiding place id); numbers are drawn within their declared range. Free-form strings
    cannot be invented: they come from ``given`` (or their default).
    """
    out: dict[str, Any] = {}
    for p in etype.params:
        if given and p.name in given and p.type == "str" and p.choices is None:
            out[p.name] = given[p.name]
        elif not randomise and not p.required:
            out[p.name] = p.default
        else:
            out[p.name] = _random_value(p, plan, rng)
    return out


def _random_value(p: Param, plan: FloorPlan, rng: np.random.Generator) -> Any:
    if p.choices is not None:
        return p.choices[int(rng.integers(len(p.choices)))]
    if p.type in ("float", "int"):
        d = 1.0 if p.required else float(p.default)
        lo = p.min if p.min is not None else min(d - abs(d), d - 1.0)
        hi = p.max if p.max is not None else max(d + abs(d), d + 1.0)
        if p.type == "int":
            return int(rng.integers(math.ceil(lo), math.floor(hi) + 1))
        return float(rng.uniform(lo, hi))
    if p.type == "bool":
        return bool(rng.integers(2))
    if p.type == "hiding_place":
        if not plan.hiding_places:
            raise ElementCheckError(f"parameter {p.name!r} needs a plan with hiding places")
        return plan.hiding_places[int(rng.integers(len(plan.hiding_places)))].id
    if p.type == "point":
        return list(_free_point(plan, rng))
    if p.type == "polyline":
        pts = [_free_point(plan, rng)]
        floor = plan.walkable.buffer(-0.3)
        while len(pts) < int(rng.integers(2, 4)):
            for _ in range(200):
                a, r = rng.uniform(0, 2 * math.pi), rng.uniform(1.0, 4.0)
                q = (pts[-1][0] + r * math.cos(a), pts[-1][1] + r * math.sin(a))
                if floor.covers(Point(q)):
                    pts.append(q)
                    break
            else:
                break
        if len(pts) < 2:
            pts.append((pts[0][0] + 0.5, pts[0][1]))
        return [list(q) for q in pts]
    if p.required:
        raise ElementCheckError(f"cannot invent a value for required {p.type} parameter {p.name!r}; pass examples=")
    return p.default


def _free_point(plan: FloorPlan, rng: np.random.Generator) -> tuple[float, float]:
    """A random point on walkable floor at least 0.5 m from anything blocking."""
    floor = plan.walkable.buffer(-0.5)
    if floor.is_empty:
        floor = plan.walkable
    minx, miny, maxx, maxy = floor.bounds
    for _ in range(10_000):
        q = (float(rng.uniform(minx, maxx)), float(rng.uniform(miny, maxy)))
        if floor.covers(Point(q)):
            return (round(q[0], 3), round(q[1], 3))
    raise ElementCheckError("the plan has no free floor to place an element on")


def invalid_values(p: Param) -> list[Any]:
    """Values ``p`` must reject: outside its range, not a choice, or of the wrong type."""
    bad: list[Any] = []
    if p.min is not None:
        bad.append(p.min - max(1.0, abs(p.min)))
    if p.max is not None:
        bad.append(p.max + max(1.0, abs(p.max)))
    if p.choices is not None:
        bad.append("__not_a_choice__")
    wrong_type: dict[str, list[Any]] = {
        "float": ["abc", float("nan")],
        "int": ["abc", 1.5],
        "bool": ["yes"],
        "str": [42, ""],
        "point": [[1.0], "here", [1.0, "x"]],
        "polyline": [[[0.0, 0.0]], "line"],
        "hiding_place": ["__no_such_hiding_place__", 7],
    }
    bad += wrong_type[p.type]
    return bad


# ---------------------------------------------------------------------- the check
def check_element(
    element_type: ElementType,
    plan: FloorPlan | None = None,
    *,
    examples: Sequence[Mapping[str, Any]] = (),
    samples: int = 8,
    seed: int = 0,
    cell: float = CELL,
) -> None:
    """Check that ``element_type`` keeps the element contract; raise :class:`ElementCheckError` if not.

    Args:
        element_type: the type under test (it need not be registered by any plugin).
        plan: where to build it; :func:`reference_plan` by default.
        examples: extra parameter sets that must build (say, one exercising each ``style``).
        samples: how many random valid parameter sets to try.
        seed: seed of the random parameters (same seed, same parameters).
        cell: grid cell size for the raster check.
    """
    if not isinstance(element_type, ElementType):
        raise ElementCheckError(f"{element_type!r} is not an asi_design.elements.ElementType")
    et = element_type
    base = plan if plan is not None else reference_plan()
    base = base.replace(elements=())
    _check_declaration(et)
    rng = np.random.default_rng(seed)
    given = dict(examples[0]) if examples else None
    _check_rejections(et, base, sample_params(et, base, rng, randomise=False, given=given))

    sets = [("defaults", sample_params(et, base, rng, randomise=False, given=given))]
    sets += [(f"example {k}", dict(e)) for k, e in enumerate(examples)]
    must_build = len(sets)
    sets += [(f"random set {k} (seed {seed})", sample_params(et, base, rng, given=given)) for k in range(samples)]
    built = 0
    for k, (label, params) in enumerate(sets):
        try:
            out = apply_element(base, et, params)
        except PluginError as exc:
            raise ElementCheckError(f"{et.kind}: {label} {params}: {exc}") from exc
        except PlanError as exc:
            if k < must_build:
                raise ElementCheckError(f"{et.kind}: {label} {params} do not build: {exc}") from exc
            continue  # a random combination the element rightly refuses (depth > width, ...)
        built += 1
        _check_built(et, base, out, params, label, cell)
    if samples and built == must_build:
        raise ElementCheckError(f"{et.kind}: none of {samples} random valid parameter sets built")


def _check_declaration(et: ElementType) -> None:
    if not et.description.strip():
        raise ElementCheckError(f"{et.kind}: the element has no description")
    undocumented = [p.name for p in et.params if not p.doc.strip()]
    if undocumented:  # optional, but 'asi-design plugins show' is all a plan author sees of a parameter
        warnings.warn(
            f"{et.kind}: parameter{'s' if len(undocumented) > 1 else ''} "
            f"{', '.join(map(repr, undocumented))} {'have' if len(undocumented) > 1 else 'has'} no doc",
            UserWarning,
            stacklevel=3,
        )
    if not any(et.flags):
        raise ElementCheckError(f"{et.kind}: blocks nothing (all three flags false); the rasteriser would ignore it")


def _check_rejections(et: ElementType, base: FloorPlan, good: dict[str, Any]) -> None:
    def must_fail(params: dict[str, Any], name: str, what: str) -> None:
        try:
            apply_element(base, et, params, index=0)
        except PlanError as exc:
            if not (exc.where or "").startswith(f"elements[0].{name}"):
                raise ElementCheckError(
                    f"{et.kind}: {what} is rejected, but the error names {exc.where!r}, not elements[0].{name}: {exc}"
                ) from exc
            return
        raise ElementCheckError(f"{et.kind}: {what} is accepted")

    for p in et.params:
        for bad in invalid_values(p):
            must_fail({**good, p.name: bad}, p.name, f"{p.name} = {bad!r}")
        if p.required:
            must_fail({k: v for k, v in good.items() if k != p.name}, p.name, f"leaving out required {p.name!r}")
    must_fail({**good, "no_such_parameter": 1}, "no_such_parameter", "an unknown parameter")


def _check_built(
    et: ElementType, base: FloorPlan, out: FloorPlan, params: dict[str, Any], label: str, cell: float
) -> None:
    where = f"{et.kind} with {label} {params}"
    added = out.obstacles[len(base.obstacles) :]
    changed_hiding = [h for h in out.hiding_places if h not in base.hiding_places]
    if label == "defaults" and not (added or out.walls != base.walls or changed_hiding):
        raise ElementCheckError(f"{where}: adds nothing with its defaults")
    again = apply_element(base, et, params)
    if _signature(again) != _signature(out):
        raise ElementCheckError(f"{where}: two builds with the same parameters differ")
    for k, ob in enumerate(added):
        outside = ob.area.difference(base.outline).area
        if outside > 1e-6:
            raise ElementCheckError(f"{where}: obstacle {k} has {outside:.3g} m2 outside the building")
    _check_raster(et, base, out, added, where, cell)


def _signature(plan: FloorPlan) -> tuple:
    return (
        tuple(
            (
                shapely.normalize(o.area).wkb,
                o.blocks_shooter,
                o.blocks_occupants,
                o.blocks_sight,
                o.kind,
                o.active_after,
            )
            for o in plan.obstacles
        ),
        plan.walls,
        plan.doors,
        tuple((h.id, shapely.normalize(h.area).wkb, h.capacity, h.protected) for h in plan.hiding_places),
    )


def _check_raster(
    et: ElementType, base: FloorPlan, out: FloorPlan, added: Sequence[Any], where: str, cell: float
) -> None:
    """Cells the element covers show its flags; cells well away from it do not change.

    An obstacle with ``active_after > 0`` blocks from that time, as the rasteriser draws it: the
    shooter (and sight, when it blocks the shooter too) through ``lock_time``, occupants through
    ``occupant_lock_time``; a cell that already blocks from the start satisfies either.
    """
    g0, g1 = rasterize(base, cell=cell), rasterize(out, cell=cell)
    if g0.shape != g1.shape:
        raise ElementCheckError(f"{where}: the element changed the grid's extent")
    frame = GridFrame(g1.origin, g1.cell, g1.shape)
    ext = g0.wall_kind == 2
    touched = np.zeros(g1.shape, bool)
    lock0, lock1 = _times(g0.lock_time, g0.shape), _times(g1.lock_time, g1.shape)
    occ0, occ1 = _times(g0.occupant_lock_time, g0.shape), _times(g1.occupant_lock_time, g1.shape)
    timed_layer = {"blocks_shooter": (lock0, lock1), "blocks_sight": (lock0, lock1), "blocks_occupants": (occ0, occ1)}
    for ob in added:
        cells = cells_touched(ob.area, frame) & ~ext
        touched |= cells
        for layer, flag in zip(_LAYERS, et.flags):
            new, old = getattr(g1, layer)[cells], getattr(g0, layer)[cells]
            t0, t1 = (t[cells] for t in timed_layer[layer])
            timed = ob.active_after > 0 and (layer == "blocks_occupants" or ob.blocks_shooter)
            if flag and timed:
                bad = (~(new | (t1 <= ob.active_after))).sum()
                what = (
                    f"{layer} from {ob.active_after:g} s "
                    f"({'occupant_lock_time' if layer == 'blocks_occupants' else 'lock_time'})"
                )
            elif flag:
                bad = (~new).sum()
                what = f"{layer} set"
            else:
                bad = ((new != old) | ((t1 != t0) & (layer != "blocks_sight"))).sum()
                what = f"{layer} unchanged (the type does not declare it)"
            if bad:
                raise ElementCheckError(
                    f"{where}: {bad} of {cells.sum()} cells under the geometry are not {what}; every obstacle "
                    "must carry exactly the type's flags, on floor inside the exterior wall"
                )
    if not touched.any() and added:
        raise ElementCheckError(f"{where}: its geometry covers no grid cell at {cell:g} m")
    _check_far_cells_unchanged(g0, g1, added, where)
    for h in out.hiding_places:
        if h.protected and h.id in g1.hiding_names and not g1.hiding_protected[g1.hiding_names.index(h.id)]:
            raise ElementCheckError(f"{where}: hiding place {h.id!r} is protected but the grid does not say so")


def _times(layer: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
    """A grid's lock-time layer, ``inf`` everywhere when it has none."""
    return np.full(shape, np.inf, np.float32) if layer is None else layer


def _check_far_cells_unchanged(g0: Any, g1: Any, added: Sequence[Any], where: str) -> None:
    if not added:
        far = np.ones(g0.shape, bool)
    else:
        geom = shapely.union_all([ob.area for ob in added])
        rc = np.indices(g0.shape).reshape(2, -1).T
        xy = g0.cell_to_world(rc)
        dist = shapely.distance(geom, shapely.points(xy)).reshape(g0.shape)
        far = dist > 2.0 * g0.cell
    for layer in _LAYERS + ("wall_kind",):
        diff = (getattr(g0, layer) != getattr(g1, layer)) & far
        if diff.any():
            i, j = np.argwhere(diff)[0]
            x, y = g0.cell_to_world(np.array([i, j]))
            raise ElementCheckError(
                f"{where}: {diff.sum()} cells away from its geometry changed {layer}, e.g. near ({x:.2f}, {y:.2f})"
            )
    for name in ("lock_time", "occupant_lock_time"):
        t0, t1 = _times(getattr(g0, name), g0.shape), _times(getattr(g1, name), g1.shape)
        if ((t0 != t1) & far).any():
            raise ElementCheckError(f"{where}: {name} changed away from its geometry")


# ---------------------------------------------------------------------- shooters
_ACTIONS_TEXT = ", ".join(f"{k} {n}" for k, n in enumerate(ACTION_NAMES))
ShooterLike = Any  # an object with act(obs, state), or a callable (a class) that makes one


def check_shooter(
    shooter: ShooterLike,
    *,
    plan: FloorPlan | None = None,
    config: SimConfig | None = None,
    n_envs: int = 3,
    seed: int = 0,
) -> None:
    """Check that a shooter policy keeps the shooter contract; raise :class:`ShooterCheckError` if not.

    The shooter plays whole episodes of ``plan`` in the simulator, as ``run_episodes`` drives it
    (``reset(n_envs)`` first when it has one, then ``act(obs, state)`` once per step), four times:

    1. ``n_envs`` envs, two episodes each: every ``act`` must return one action per env, a numpy
       integer array of shape ``(E,)`` with values in ``0 .. N_ACTIONS - 1``;
    2. the same again with a fresh shooter: the same actions (deterministic for a seed);
    3. only the second episode of each env, played first by a fresh shooter: the same actions
       as in run 1, where it followed another episode (nothing leaks from one episode into the
       next);
    4. the first two episodes with one env: the same actions as beside ``n_envs - 1`` others
       (the simulator's records never depend on the batch width, so a shooter's must not).

    Args:
        shooter: the policy, or a factory (its class, a registered factory, a lambda) that makes
            one with no arguments. Only a factory lets runs 2-4 start from a fresh shooter; an
            object is reused (its ``reset`` hook must then forget every episode).
        plan: where to play; :func:`reference_plan` by default.
        config: the rules; ``SimConfig(response_time=20.0)`` by default (20 s episodes, the
            ``default`` preset otherwise). A shorter episode checks faster.
        n_envs: the batch width of runs 1-3 (at least 2).
        seed: the run seed.
    """
    make, fresh = _shooter_factory(shooter)
    if n_envs < 2:
        raise ValueError(f"n_envs must be >= 2 (the check compares 1 env with several), got {n_envs}")
    cfg = config if config is not None else SimConfig(response_time=20.0)
    world = build_world(plan if plan is not None else reference_plan())
    first = make()
    name = _shooter_name(shooter, first)
    if getattr(first, "present", True) is False and cfg.shooter_present:
        cfg = cfg.replace(shooter_present=False)  # --shooter none, as run_episodes does
    E = int(n_envs)
    base = _play(first, world, cfg, name, n_envs=E, first=0, episodes=2 * E, seed=seed)
    again = _play(make(), world, cfg, name, n_envs=E, first=0, episodes=2 * E, seed=seed)
    twice = "a second fresh shooter" if fresh else "the same shooter object, run again,"
    _same_actions(
        name,
        base,
        again,
        range(2 * E),
        f"is not deterministic for a seed: {twice} played episode {{k}} differently {{where}}",
        "draw randomness from asi_design.core.streams.episode_uniforms(state, stream), a pure function of the "
        "episode and step, never from random, np.random or a generator seeded once",
    )
    later = _play(make(), world, cfg, name, n_envs=E, first=E, episodes=E, seed=seed)
    _same_actions(
        name,
        base,
        later,
        range(E, 2 * E),
        "carries state from one episode into the next: episode {k}, played after another on the same env, "
        "differs {where} from the same episode played first",
        "forget an env's state where state.episode_step == 0 (a new episode starts there), and everything "
        "in reset(n_envs), which run_episodes calls before every batch",
    )
    single = _play(make(), world, cfg, name, n_envs=1, first=0, episodes=2, seed=seed)
    _same_actions(
        name,
        base,
        single,
        range(2),
        f"depends on the batch: episode {{k}} differs {{where}} when played with 1 env instead of beside {E - 1} others",
        "keep per-env state per row of obs, draw randomness per episode (episode_uniforms(state, stream)), "
        "and let nothing one env sees change another's action",
    )


def _shooter_factory(shooter: ShooterLike) -> tuple[Callable[[], Any], bool]:
    """``(make, fresh)``: a function giving the shooter to run, and whether each call makes a new one."""
    if isinstance(shooter, type) or (callable(shooter) and not callable(getattr(shooter, "act", None))):
        label = getattr(shooter, "__qualname__", None) or repr(shooter)

        def make() -> Any:
            try:
                made = shooter()
            except Exception as exc:
                raise ShooterCheckError(
                    f"shooter factory {label}: calling it with no arguments failed: {type(exc).__name__}: {exc}; "
                    "give every option a default (a registered factory is called as factory(**options))"
                ) from exc
            if not callable(getattr(made, "act", None)):
                raise ShooterCheckError(
                    f"shooter factory {label} returned {type(made).__name__}, which has no act(obs, state) method"
                )
            return made

        return make, True
    if callable(getattr(shooter, "act", None)):
        return (lambda: shooter), False
    raise ShooterCheckError(
        f"{shooter!r} is neither a shooter (an object with act(obs, state)) nor a factory that makes one"
    )


def _shooter_name(spec: Any, made: Any) -> str:
    if isinstance(spec, type):
        return f"shooter {spec.__qualname__}"
    return f"shooter {type(made).__qualname__}"


def _play(
    shooter: Any,
    world: Any,
    cfg: SimConfig,
    name: str,
    *,
    n_envs: int,
    first: int,
    episodes: int,
    seed: int,
) -> dict[int, list[int]]:
    """Run ``episodes`` episodes from index ``first``; every episode's actions, checked as they come."""
    sim = Simulator(
        world, config=cfg, n_envs=min(n_envs, episodes), seed=seed, max_episodes=episodes, first_episode=first
    )
    obs = sim.reset()
    E = sim.n_envs
    reset = getattr(shooter, "reset", None)
    if callable(reset):
        try:
            reset(E)
        except Exception as exc:
            raise ShooterCheckError(
                f"{name}: reset({E}) raised {type(exc).__name__}: {exc}; run_episodes calls reset(n_envs) "
                "before every batch, with the number of envs"
            ) from exc
    state = sim.policy_state
    log: dict[int, list[int]] = {}
    guard = (cfg.cap_steps + 2) * (episodes // E + 2)
    while sim.alive.any():
        alive, index, steps = sim.alive, sim.episode_index, np.asarray(state.episode_step).copy()
        at = f"episode {int(index[alive][0])}, step {int(steps[alive][0])}"
        try:
            out = shooter.act(obs, state)
        except ContractError:
            raise
        except Exception as exc:
            raise ShooterCheckError(
                f"{name}: act(obs, state) raised {type(exc).__name__}: {exc} ({at}, {E} env{'s' * (E > 1)}, "
                f"obs of shape {obs.shape})"
            ) from exc
        actions = _checked_actions(out, E, name, at, index, alive)
        for i in np.flatnonzero(alive):
            log.setdefault(int(index[i]), []).append(int(actions[i]))
        obs, *_ = sim.step(actions)
        guard -= 1
        if guard < 0:  # pragma: no cover - the time cap ends every episode
            raise ShooterCheckError(f"{name}: episodes did not end within the time cap")
    return log


def _checked_actions(out: Any, E: int, name: str, at: str, index: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """``out`` as int64 actions, or the :class:`ShooterCheckError` saying what is wrong with it."""
    want = f"return one action per env (row of obs): a numpy integer array of shape ({E},), values 0..{N_ACTIONS - 1}"
    if out is None:
        raise ShooterCheckError(f"{name}: act() returned None ({at}); {want}")
    try:
        a = np.asarray(out)
    except Exception as exc:
        raise ShooterCheckError(f"{name}: act() returned {type(out).__name__}, not an array ({at}); {want}") from exc
    if a.dtype.kind in "USO" and a.size and all(isinstance(v, str) for v in a.ravel().tolist()):
        raise ShooterCheckError(
            f"{name}: act() returned action names ({str(a.ravel()[0])!r}, ...) ({at}); return action indices "
            f"({_ACTIONS_TEXT}; asi_design.sim.ACTION_NAMES.index(name))"
        )
    if a.ndim == 0:
        raise ShooterCheckError(f"{name}: act() returned a scalar ({a.item()!r}) ({at}); {want}")
    if a.shape != (E,):
        raise ShooterCheckError(f"{name}: act() returned shape {a.shape}, expected ({E},) ({at}); {want}")
    if a.dtype.kind not in "iu":
        what = "bool" if a.dtype.kind == "b" else str(a.dtype)
        raise ShooterCheckError(
            f"{name}: act() returned {what} actions ({at}); {want} (np.int64): the simulator would cut a float "
            "such as 1.7 to 1"
        )
    bad = np.flatnonzero((a < 0) | (a >= N_ACTIONS))
    if bad.size:
        i = int(bad[0])
        raise ShooterCheckError(
            f"{name}: act() returned {int(a[i])} for env {i} ({at}); actions are 0..{N_ACTIONS - 1} "
            f"({_ACTIONS_TEXT}); the simulator would take any other value for standing still"
        )
    return a.astype(np.int64, copy=True)


def _same_actions(
    name: str,
    want: dict[int, list[int]],
    got: dict[int, list[int]],
    episodes: range,
    problem: str,
    fix: str,
) -> None:
    for k in episodes:
        a, b = want.get(k, []), got.get(k, [])
        if a == b:
            continue
        step = next((s for s, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        if step < min(len(a), len(b)):
            where = f"from step {step} (action {a[step]}, then {b[step]})"
        else:
            where = f"in length ({len(a)} steps, then {len(b)})"
        raise ShooterCheckError(f"{name} {problem.format(k=k, where=where)}; {fix}")


# ---------------------------------------------------------------------- loaders
_GARBLED: dict[str, bytes] = {
    "an empty file": b"",
    "binary junk": bytes(range(256)) * 4,
    "text that is no plan": b"this is not a floor plan {[(\n\x00",
}


def check_loader(
    loader: Loader,
    sample: str | Path | None = None,
    *,
    options: Mapping[str, Any] | None = None,
    bad_files: Sequence[str | Path] = (),
    tol: float = 0.01,
) -> None:
    """Check that a floor-plan loader keeps the loader contract; raise :class:`LoaderCheckError` if not.

    1. The declaration: a name, suffixes such as ``.geojson`` (lower case, with the dot),
       callable ``read`` (and ``write``, when given), option names as strings.
    2. ``read(sample, **options)`` returns a :class:`~asi_design.plan.FloorPlan` that passes the
       design check (:func:`asi_design.world.check.design_check`: the plan's own checks and what
       the raster shows, a shooter spawn with free cells among them), the same plan twice.
    3. Garbled files (empty, binary junk, text that is no plan, the sample cut in half, and
       ``bad_files``) raise :class:`~asi_design.core.errors.PlanError` (``PlanFormatError`` for a
       file that cannot be parsed) naming the file, never ``ValueError``, ``KeyError`` or the
       parser's own error; the half file may also read as a valid plan.
    4. With a writer: read -> write -> read gives the same plan
       (:func:`asi_design.plan.diff.plan_differences` within ``tol`` metres).

    Args:
        loader: the :class:`~asi_design.io.Loader` under test (it need not be registered).
        sample: a valid file in the loader's format; a loader with a writer may leave it out
            (the check then writes :func:`reference_plan` with it and reads that).
        options: read options to pass (names from ``loader.options``).
        bad_files: more files that must be refused with a ``PlanError``.
        tol: length tolerance of the round trip, metres.
    """
    if not isinstance(loader, Loader):
        raise LoaderCheckError(f"{loader!r} is not an asi_design.io.Loader")
    name = f"loader {loader.name!r}"
    _check_loader_declaration(loader, name)
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(loader.options))
    if unknown:
        raise LoaderCheckError(f"{name}: options {unknown} are not in loader.options {loader.options}")
    with tempfile.TemporaryDirectory(prefix="asi-check-loader-") as tmp:
        folder = Path(tmp)
        suffix = loader.suffixes[0]
        if sample is None:
            if loader.write is None:
                raise LoaderCheckError(f"{name} cannot write: pass sample=, the path of a valid {suffix} file")
            sample = folder / f"reference{suffix}"
            _write(loader, name, reference_plan(), sample)
        path = Path(sample)
        plan = _read_valid(loader, name, path, opts)
        again = _read(loader, name, path, opts)
        diff = plan_differences(plan, again, tol=tol)
        if diff or again.fingerprint() != plan.fingerprint():
            raise LoaderCheckError(
                f"{name}: reading {path.name} twice gives two plans ({'; '.join(diff[:3]) or 'fingerprints differ'}); "
                "read must be deterministic"
            )
        data = path.read_bytes()
        cases = dict(_GARBLED)
        if len(data) >= 32:
            cases["the sample cut in half"] = data[: len(data) // 2]
        for k, (what, content) in enumerate(cases.items()):
            bad = folder / f"garbled-{k}{suffix}"
            bad.write_bytes(content)
            _must_refuse(loader, name, bad, what, opts, may_read=what == "the sample cut in half")
        for extra in bad_files:
            _must_refuse(loader, name, Path(extra), f"bad file {Path(extra).name}", opts, may_read=False)
        if loader.write is not None:
            out = folder / f"round-trip{suffix}"
            _write(loader, name, plan, out)
            back = _read(loader, name, out, opts)
            diff = plan_differences(plan, back, tol=tol)
            if diff:
                shown = "; ".join(diff[:5]) + (f"; and {len(diff) - 5} more" if len(diff) > 5 else "")
                raise LoaderCheckError(
                    f"{name}: read -> write -> read changes the plan of {path.name} (first read vs second): {shown}; "
                    "write must keep everything read gives back"
                )


def _check_loader_declaration(loader: Loader, name: str) -> None:
    if not isinstance(loader.name, str) or not loader.name.strip():
        raise LoaderCheckError(f"{loader!r}: the loader has no name")
    if isinstance(loader.suffixes, str) or not loader.suffixes:
        raise LoaderCheckError(f"{name}: suffixes must be a non-empty tuple such as ('.geojson',)")
    for s in loader.suffixes:
        if not (isinstance(s, str) and s.startswith(".") and len(s) > 1 and s == s.lower()):
            raise LoaderCheckError(f"{name}: suffix {s!r} must be lower case and start with a dot ('.geojson')")
    if not callable(loader.read):
        raise LoaderCheckError(f"{name}: read is not callable; read(path, **options) -> FloorPlan")
    if loader.write is not None and not callable(loader.write):
        raise LoaderCheckError(f"{name}: write is neither None nor callable; write(plan, path) -> None")
    if isinstance(loader.options, str) or not all(isinstance(o, str) for o in loader.options):
        raise LoaderCheckError(f"{name}: options must be a tuple of option names, got {loader.options!r}")


def _read(loader: Loader, name: str, path: Path, opts: Mapping[str, Any]) -> FloorPlan:
    try:
        plan = loader.read(path, **opts)
    except PlanError as exc:
        raise LoaderCheckError(f"{name}: the valid file {path.name} is refused: {exc}") from exc
    except Exception as exc:
        raise LoaderCheckError(
            f"{name}: reading the valid file {path.name} raised {type(exc).__name__}: {exc}; "
            "a loader raises only PlanError (asi_design.core.errors), and only for a bad file"
        ) from exc
    if not isinstance(plan, FloorPlan):
        raise LoaderCheckError(
            f"{name}: read({path.name}) returned {type(plan).__name__}, not an asi_design.plan.FloorPlan"
        )
    return plan


def _read_valid(loader: Loader, name: str, path: Path, opts: Mapping[str, Any]) -> FloorPlan:
    plan = _read(loader, name, path, opts)
    try:
        found = design_check(plan)
    except Exception as exc:
        raise LoaderCheckError(
            f"{name}: the plan read from {path.name} breaks the design check itself: {type(exc).__name__}: {exc}; "
            "build the plan from asi_design.plan classes and call asi_design.plan.checks.require_valid(plan, "
            "str(path)) last"
        ) from exc
    if found.errors:
        first = found.errors[0]
        hint = (
            "; the file has no shooter spawn: return asi_design.plan.spawn.with_default_spawn(plan) (the default "
            "square inside the main entrance)"
            if plan.shooter_spawn is None
            else "; call asi_design.plan.checks.require_valid(plan, str(path)) last, so that a broken plan is "
            "refused with a GeometryError naming the file"
        )
        n = len(found.errors)
        raise LoaderCheckError(
            f"{name}: read({path.name}) returned a plan with {n} error{'s' * (n > 1)}, first "
            f"{first.where or 'plan'}: {first.message}{hint}"
        )
    return plan


def _must_refuse(loader: Loader, name: str, path: Path, what: str, opts: Mapping[str, Any], *, may_read: bool) -> None:
    try:
        plan = loader.read(path, **opts)
    except PlanError as exc:
        if not (exc.path or path.name in str(exc)):
            raise LoaderCheckError(
                f"{name}: {what} is refused, but the PlanError does not name the file: {exc}; "
                "raise PlanError(message, path=str(path), where=...) (where: the key or element at fault, if known)"
            ) from exc
        return
    except Exception as exc:
        raise LoaderCheckError(
            f"{name}: {what} raised {type(exc).__name__}: {exc}; catch what the parser raises and raise "
            "asi_design.core.errors.PlanFormatError(message, path=str(path)) (a PlanError) instead"
        ) from exc
    if not may_read:
        raise LoaderCheckError(
            f"{name}: {what} ({path.name}) reads as a plan ({type(plan).__name__}); raise "
            "asi_design.core.errors.PlanFormatError(message, path=str(path)) for a file that is no plan"
        )
    if not isinstance(plan, FloorPlan) or design_check(plan).errors:
        raise LoaderCheckError(
            f"{name}: {what} reads as a broken plan instead of raising PlanError; call "
            "asi_design.plan.checks.require_valid(plan, str(path)) last"
        )


def _write(loader: Loader, name: str, plan: FloorPlan, path: Path) -> None:
    assert loader.write is not None
    try:
        loader.write(plan, path)
    except Exception as exc:
        raise LoaderCheckError(
            f"{name}: write(plan, {path.name}) raised {type(exc).__name__}: {exc} (plan {plan.name!r})"
        ) from exc
    if not path.is_file() or path.stat().st_size == 0:
        raise LoaderCheckError(
            f"{name}: write(plan, path) left no file at the path it was given ({path.name}); "
            "save_plan renames that path into place"
        )


# ---------------------------------------------------------------------- metrics
def check_metric(
    metric: Metric,
    contexts: Sequence[RunContext] | None = None,
    *,
    plan: FloorPlan | None = None,
    runs: int = 4,
    seed: int = 0,
    allow_missing: bool = False,
) -> None:
    """Check that a metric keeps the metric contract; raise :class:`MetricCheckError` if not.

    1. The declaration: a name of lower case letters, digits and underscores that is none of
       the built-in columns, a callable ``function``, ``digits`` a whole number >= 0.
    2. On real runs (``contexts``, or ``runs`` runs of ``plan`` with the greedy shooter, sight
       exposure tracked, 60 s each) ``function(ctx)`` returns a real number (``int``, ``float``,
       a numpy number; never a string, a bool or an array), finite (NaN or ``None``, "does not
       apply", only with ``allow_missing``, and then not on every run), ``>= 0`` when declared
       ``nonnegative``, and the same value when asked twice.
    3. On a run with no occupants it returns a number or NaN / ``None`` (never raises, never
       ``inf``), ``>= 0`` when ``nonnegative``.

    Args:
        metric: the :class:`~asi_design.runs.metrics.Metric` under test (it need not be registered).
        contexts: the runs to compute it on; made on ``plan`` when omitted.
        plan: the plan the runs are made on; :func:`reference_plan` by default.
        runs: how many runs to make.
        seed: their seed.
        allow_missing: the metric may return NaN (or ``None``) for some real runs.
    """
    if not isinstance(metric, Metric):
        raise MetricCheckError(f"{metric!r} is not an asi_design.runs.metrics.Metric")
    name = f"metric {metric.name!r}"
    _check_metric_declaration(metric, name)
    real = list(contexts) if contexts is not None else _contexts(plan, runs=runs, seed=seed, config=None)
    if not real:
        raise MetricCheckError(f"{name}: no runs to check it on (contexts is empty)")
    values = [_metric_value(metric, name, ctx, "run") for ctx in real]
    finite = [v for v in values if v is not None and math.isfinite(v)]
    for ctx, v in zip(real, values):
        if v is not None and math.isinf(v):
            raise MetricCheckError(
                f"{name}: returned {v} on {_run_text(ctx)}; return a finite number, or NaN where it does not apply"
            )
        if (v is None or math.isnan(v)) and not allow_missing:
            raise MetricCheckError(
                f"{name}: returned {v} on {_run_text(ctx)}, a real run; NaN (or None) means 'does not apply' and is "
                "stored as missing, and a metric missing from any run is left out of comparisons; return a number "
                "(or pass allow_missing=True if it rightly does not apply to some runs)"
            )
    if not finite:
        raise MetricCheckError(f"{name}: returned NaN (or None) on every one of {len(real)} real runs")
    empty = _contexts(plan, runs=1, seed=seed, config=SimConfig(occupants=0, track_exposure=True, response_time=10.0))
    for ctx in empty:
        v = _metric_value(metric, name, ctx, "run with no occupants")
        if v is not None and math.isinf(v):
            raise MetricCheckError(
                f"{name}: returned {v} on a run with no occupants; return 0, or NaN where it does not apply "
                "(guard divisions by record.occupants)"
            )


def _check_metric_declaration(metric: Metric, name: str) -> None:
    n = metric.name
    if not isinstance(n, str) or not n or not n[0].isalpha() or not n.replace("_", "a").isalnum() or n != n.lower():
        raise MetricCheckError(f"{name}: the name must be lower case letters, digits and underscores, from a letter")
    if n in BUILTIN_COLUMNS or n in ("variant", "run_index", "seed"):
        raise MetricCheckError(f"{name}: the name is a built-in column of every run; choose another")
    if not callable(metric.function):
        raise MetricCheckError(f"{name}: function is not callable; function(ctx: RunContext) -> float")
    if isinstance(metric.digits, bool) or not isinstance(metric.digits, int) or metric.digits < 0:
        raise MetricCheckError(f"{name}: digits must be a whole number >= 0, got {metric.digits!r}")
    for field in ("label", "description", "unit"):
        if not isinstance(getattr(metric, field), str):
            raise MetricCheckError(f"{name}: {field} must be a string, got {getattr(metric, field)!r}")
    if not metric.description.strip():
        warnings.warn(
            f"{name}: has no description ('asi-design plugins list' and the reports' legends show it)",
            UserWarning,
            stacklevel=3,
        )


def _contexts(plan: FloorPlan | None, *, runs: int, seed: int, config: SimConfig | None) -> list[RunContext]:
    """``runs`` real runs of ``plan`` (the greedy shooter), each as a metric sees it."""
    simulated = apply_elements(plan if plan is not None else reference_plan())
    cfg = config if config is not None else SimConfig(track_exposure=True, response_time=60.0)
    grid, nav = build_world(simulated)
    records: list[EpisodeRecord] = run_episodes((grid, nav), GreedyShooter(), n_runs=runs, seed=seed, config=cfg)
    return [
        RunContext(plan=simulated, grid=grid, nav=nav, config=cfg, record=r, variant="check_metric") for r in records
    ]


def _run_text(ctx: RunContext) -> str:
    r = ctx.record
    return f"run {r.run_index} ({r.occupants} occupants, {r.harmed} harmed, {r.evacuated} evacuated)"


def _metric_value(metric: Metric, name: str, ctx: RunContext, what: str) -> float | None:
    """``metric.function(ctx)`` asked twice: the value as a float (``None`` for missing), checked."""
    where = _run_text(ctx) if what == "run" else f"a {what}"
    got: list[float | None] = []
    for _ in range(2):
        try:
            v = metric.function(ctx)
        except Exception as exc:
            hint = "" if what == "run" else "; return 0 or NaN there (guard divisions by ctx.record.occupants)"
            raise MetricCheckError(f"{name}: raised {type(exc).__name__}: {exc} on {where}{hint}") from exc
        if v is not None and (
            isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Real, np.integer, np.floating))
        ):
            raise MetricCheckError(
                f"{name}: returned {type(v).__name__} {v!r} on {where}; return a number (float), "
                "or NaN where the metric does not apply"
            )
        got.append(None if v is None else float(v))
    a, b = got
    if not (a == b or (a is not None and b is not None and math.isnan(a) and math.isnan(b))):
        raise MetricCheckError(
            f"{name}: returned {a} then {b} on {where}; a metric must be a pure function of the run (RunContext)"
        )
    if metric.nonnegative and a is not None and a < 0:
        raise MetricCheckError(
            f"{name}: is declared nonnegative=True but returned {a} on {where}; fix the value or drop nonnegative"
        )
    return a
