"""The exits case study of the reference paper, for any plan: block 0, 1, 2, ... exits and compare.

Liu et al. (sections 3-4) simulate their office with the entrance and all six exits open, with
each exit blocked in turn (6 configurations) and with every pair blocked (15), 100 runs each,
and analyse the runs on two levels with one-way ANOVAs:

1. **by number of exits**: full access vs five vs four available exits, runs pooled within each
   count (their F(2, 2197) for harm and evacuation, Figure 5);
2. **by configuration within a count**: the full-access case with the six one-exit closures
   (F(6, 693), Figure 6), and the fifteen two-exit closures among themselves (F(14, 1485),
   Table 2). We follow that grouping: the one-blocked level includes full access, deeper
   levels compare only their own configurations.

Per-exit importance is the drop in evacuation (and rise in harm) when that exit alone is
blocked, against full access, with a Welch 95 % CI; it names the exits that matter most, the
paper's "exits 1, 2 and 5" finding. The main entrance is never blocked.

This module sets the study up (which configurations, one variant each); its analysis and
report are :mod:`asi_design.analysis.study`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

from asi_design.core.defaults import BLOCK, CELL, RUNS, SEED
from asi_design.core.errors import AsiDesignError
from asi_design.plan.floorplan import FloorPlan
from asi_design.runs.variant import Batch, make_variant

__all__ = [
    "StudyError",
    "config_label",
    "config_name",
    "count_label",
    "exit_configurations",
    "exit_study",
    "parse_counts",
]


class StudyError(AsiDesignError):
    """A study cannot be set up as asked (a count of blocked exits the plan does not allow)."""

    exit_code = 2


def parse_counts(text: str, n_exits: int) -> list[int]:
    """``"0-2"`` -> ``[0, 1, 2]``; ``"1,3"`` -> ``[1, 3]``; each within ``0..n_exits``."""
    out: set[int] = set()
    try:
        for part in str(text).split(","):
            part = part.strip()
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                out.update(range(lo, hi + 1))
            elif part:
                out.add(int(part))
    except ValueError:
        raise StudyError(f"--blocked: expected counts like 0-2 or 0,1,2, got {text!r}") from None
    if not out:
        raise StudyError(f"--blocked: expected counts like 0-2 or 0,1,2, got {text!r}")
    bad = sorted(k for k in out if not 0 <= k <= n_exits)
    if bad:
        raise StudyError(
            f"--blocked: the plan has {n_exits} exits besides the main entrance; "
            f"cannot block {', '.join(map(str, bad))}"
        )
    return sorted(out)


def exit_configurations(plan: FloorPlan, counts: Sequence[int]) -> list[tuple[str, ...]]:
    """Every set of blocked exits with a size in ``counts``, by size, then in the plan's exit order."""
    ids = list(plan.exit_ids)
    return [combo for k in sorted(set(counts)) for combo in itertools.combinations(ids, k)]


def config_name(blocked: Sequence[str]) -> str:
    """The variant name: ``full access``, ``no exit-1``, ``no exit-1, exit-2``."""
    return "full access" if not blocked else "no " + ", ".join(blocked)


def config_label(blocked: Sequence[str]) -> str:
    """The study's wording: ``exit-1 and exit-2 not available``."""
    if not blocked:
        return "full access"
    names = list(blocked)
    joined = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    return f"{joined} not available"


def count_label(k: int, n_exits: int) -> str:
    """``full access`` for no blocked exit, else ``5 available exits``: the study's levels."""
    left = n_exits - k
    return "full access" if k == 0 else f"{left} available exit{'' if left == 1 else 's'}"


def exit_study(
    plan: FloorPlan,
    *,
    counts: Sequence[int],
    runs: int = RUNS,
    seed: int = SEED,
    preset: str = "default",
    sim: Mapping[str, Any] | None = None,
    shooter: str = "ppo",
    shooter_id: str | None = None,
    cell: float = CELL,
    block: int = BLOCK,
    paired: bool = False,
) -> Batch:
    """The study's batch: one variant per exit configuration (22 for 0-2 of 6 exits).

    Independent groups by default (each configuration's seed from its name), as the study's
    one-way ANOVAs assume; ``paired`` runs every configuration with the batch seed instead
    (common random numbers: the same occupants and spawn in every configuration).
    """
    configs = exit_configurations(plan, counts)
    variants = tuple(
        make_variant(
            plan,
            name=config_name(b),
            blocked=b,
            preset=preset,
            sim=sim,
            shooter=shooter,
            shooter_id=shooter_id,
            cell=cell,
        )
        for b in configs
    )
    return Batch(
        kind="study-exits",
        name=f"{plan.name}: exits study",
        variants=variants,
        runs=runs,
        seed=seed,
        block=block,
        meta={"counts": sorted(set(counts)), "exits": list(plan.exit_ids)},
        paired=paired,
    )
