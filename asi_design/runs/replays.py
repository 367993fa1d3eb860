"""The replay's runs with occupants: the typical and the worst run of a variant, re-simulated to record them.

A batch keeps occupants' trajectories only for its first runs (``--trajectories N``: the runs
with index below N), yet the report's replay shows the runs worth watching
(:func:`~asi_design.sim.records.representative_runs`: the typical one, the most harmed one)
chosen over all of a variant's runs. :func:`with_replay_trajectories` re-simulates those of
them that lack a trajectory, one run each: an episode is fully determined by the variant's seed
and its run index, and recording trajectories changes no number, so the re-run must give the
stored record again, now with every occupant's position and state per frame. It is checked: a
re-run that differs from the stored run (the store made by another build, a shooter that is not
deterministic) is an error rather than a replay of some other incident.

The world and the shooter are built as the batch built them (:func:`~asi_design.runs.execute.simulate_block`):
the plan without its element specs, :func:`~asi_design.world.build_world` (cached per process)
and the shooter cache of :mod:`~asi_design.runs.execute`, so after a batch in the same process
only the runs themselves cost time. What is re-simulated goes to the replay only: the store and
the trajectory export (``--trajectories``) are left as they were.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Sequence
from typing import Any

from asi_design.core.errors import SimulationError
from asi_design.plugins import manager
from asi_design.runs.execute import _SHOOTER_CACHE, _ship
from asi_design.runs.variant import Batch, Variant
from asi_design.shooters.registry import shooter_from_spec, shooter_label
from asi_design.sim.records import REPRESENTATIVE, EpisodeRecord, representative_positions
from asi_design.sim.simulator import run_episodes
from asi_design.world.build import build_world

__all__ = ["REPLAY_PICKS", "NotReproducibleError", "replay_run_indices", "with_replay_trajectories"]

REPLAY_PICKS = ("typical", "most harmed")
"""The runs the replay shows with occupants whatever ``--trajectories`` says (of :data:`REPRESENTATIVE`)."""

_COMPARED = ("harmed", "evacuated", "sheltered", "in_building", "duration", "end_reason")


class NotReproducibleError(SimulationError):
    """A stored run simulated again did not give the same incident."""


def replay_run_indices(records: Sequence[EpisodeRecord], picks: Iterable[str] = REPLAY_PICKS) -> list[int]:
    """The run indices of ``picks`` (names of :data:`REPRESENTATIVE`) among ``records``, each once, in order.

    Where two picks are one run (the typical run is the worst), the next of :data:`REPRESENTATIVE`
    fills in, as :func:`~asi_design.sim.records.representative_runs` fills the replay's menu.
    """
    picks = tuple(picks)
    unknown = [p for p in picks if p not in REPRESENTATIVE]
    if unknown:
        raise ValueError(f"unknown replay pick {unknown[0]!r}; choose from {', '.join(REPRESENTATIVE)}")
    at = representative_positions(records)
    out: list[int] = []
    for why in (*picks, *(r for r in REPRESENTATIVE if r not in picks)):
        if len(out) == len(picks):
            break
        if why in at and records[at[why]].run_index not in out:
            out.append(records[at[why]].run_index)
    return out


def with_replay_trajectories(
    batch: Batch,
    name: str,
    records: Sequence[EpisodeRecord] | None,
    *,
    picks: Iterable[str] = REPLAY_PICKS,
    run_indices: Collection[int] | None = None,
) -> list[EpisodeRecord]:
    """``records`` of variant ``name`` with the replay's runs carrying occupants' trajectories.

    Args:
        batch: the batch the records are of (its variant ``name`` and seed).
        name: the variant.
        records: its stored records (``None``, as :func:`~asi_design.analysis.summary.load_runs`
            leaves them undecoded: an empty list back).
        picks: which runs (names of :data:`~asi_design.sim.records.REPRESENTATIVE`), chosen
            over all of ``records``.
        run_indices: these runs instead of ``picks`` (a paired comparison shows the baseline's
            picks in every variant); indices not among ``records`` are skipped.

    Returns:
        A new list, in the order of ``records``: the chosen runs that had no trajectory replaced
        by their re-simulation (equal to the stored record, with ``occupant_trajectory`` set),
        every other record as it was.

    Raises:
        NotReproducibleError: a re-simulated run differs from the stored one.
    """
    out = list(records or ())
    wanted = replay_run_indices(out, picks) if run_indices is None else list(run_indices)
    position = {r.run_index: i for i, r in enumerate(out)}
    missing = sorted({k for k in wanted if k in position and out[position[k]].occupant_trajectory is None})
    if not missing:
        return out
    v = _variant(batch, name)
    world = build_world(v.plan, cell=v.cell, blocked_exits=v.blocked_exits)
    shooter, label = _shooter(v)
    seed = batch.variant_seed(name)
    for k in missing:
        (again,) = run_episodes(
            world, shooter, n_runs=1, seed=seed, config=v.sim, first_run=k, trajectories=k + 1, label=label
        )
        stored = out[position[k]]
        if again != stored:
            raise NotReproducibleError(_mismatch(name, k, stored, again))
        if again.occupant_trajectory is None:  # pragma: no cover - run_episodes records the runs below k + 1
            raise SimulationError(f"variant {name!r}, run {k}: simulated again, it recorded no occupants")
        out[position[k]] = again
    return out


def _variant(batch: Batch, name: str) -> Variant:
    """Variant ``name`` as a batch worker gets it (:func:`~asi_design.runs.execute._ship`): the same world cache key."""
    for v in batch.variants:
        if v.name == name:
            return _ship(v)
    raise KeyError(f"no variant {name!r} in batch {batch.name!r}")


def _shooter(v: Variant) -> tuple[Any, str]:
    """The variant's shooter and label, from the batch workers' cache (:data:`~asi_design.runs.execute._SHOOTER_CACHE`)."""
    key = (manager.generation(), v.shooter)
    cached = _SHOOTER_CACHE.get(key)
    if cached is None:
        for stale in [k for k in _SHOOTER_CACHE if k[0] != key[0]]:
            del _SHOOTER_CACHE[stale]
        cached = _SHOOTER_CACHE[key] = (shooter_from_spec(v.shooter), shooter_label(v.shooter))
    return cached


def _mismatch(name: str, k: int, stored: EpisodeRecord, again: EpisodeRecord) -> str:
    differ = [f for f in _COMPARED if getattr(stored, f) != getattr(again, f)]
    what = (
        ", ".join(f"{f} {getattr(stored, f)} stored, {getattr(again, f)} now" for f in differ)
        if differ
        else "the same outcomes but other details (paths, times)"
    )
    return (
        f"variant {name!r}, run {k}: simulated again to record its occupants for the replay, it gave another "
        f"incident than the stored run ({what}); the run is not reproducible (a store made by another "
        "version of asi-design, or a shooter that does not act the same on the same observations)"
    )
