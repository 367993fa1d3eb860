"""The vulnerability envelope's runs: every design against several shooters, on the same incidents.

``--shooters greedy,ppo,insider,oracle`` asks how a design fares against a naive, a learned, an
insider (who knows the plan and how many sat in each room at the start) and a fully informed
attacker. :func:`with_shooters` turns a batch of designs into one variant per (design,
shooter): the design's own variant keeps its name and plays the *main* shooter (the variant's
``--shooter`` when it is listed, else the first one listed), so every table, test and figure of
the report is the same as without ``--shooters``; each other shooter gets a variant named
``"<design> [<shooter>]"`` whose :attr:`~asi_design.runs.variant.Variant.design` names the design.
Run ``i`` of all of them is keyed by the same seed and ``i`` (a paired batch's seed, or in an
independent batch the seed of the design's name), so every shooter meets the same occupants,
speeds, reaction times and spawn (common random numbers) and the shooters are compared run by
run. The store hashes the shooter list with the batch, so a folder is resumed only by the same
envelope. :mod:`asi_design.analysis.envelope` analyses and reports it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path

from asi_design.core.errors import ConfigError
from asi_design.runs.variant import Batch, Variant
from asi_design.shooters.registry import SHOOTERS, check_shooter

__all__ = ["is_learned", "main_variants", "parse_shooters", "shooter_label", "with_shooters"]


def parse_shooters(text: str) -> tuple[str, ...]:
    """``"greedy, ppo,oracle"`` -> ``("greedy", "ppo", "oracle")`` (order kept, repeats dropped).

    Raises:
        ConfigError: fewer than two shooters.
    """
    names = tuple(dict.fromkeys(s.strip() for s in str(text).split(",") if s.strip()))
    if len(names) < 2:
        raise ConfigError(
            f"--shooters needs at least two shooters, comma-separated (e.g. greedy,ppo,oracle), got {text!r}"
        )
    return names


def shooter_label(spec: str) -> str:
    """How a shooter is named in variant names and tables: a registered name, or a model's folder or file name."""
    if spec in SHOOTERS:
        return spec
    p = Path(spec)
    return p.name if p.is_dir() or not p.suffix else p.stem


def is_learned(spec: str, shooter_id: str | None) -> bool:
    """Whether a shooter is a trained model (``ppo`` or a model folder): it has a model fingerprint."""
    return shooter_id is not None or spec == "ppo"


def with_shooters(batch: Batch, shooters: Sequence[str], *, ids: Mapping[str, str | None] | None = None) -> Batch:
    """``batch`` with every design played by every shooter in ``shooters`` (see the module docstring).

    Args:
        ids: each shooter's fingerprint (:func:`~asi_design.shooters.registry.check_shooter`),
            worked out here when not given.

    Raises:
        UnknownNameError, ModelError: a shooter that cannot be built.
        AsiDesignError: two shooters with the same label (two model folders of one name).
    """
    shooters = tuple(shooters)
    if ids is None:
        ids = {s: check_shooter(s) for s in shooters}
    labels = [shooter_label(s) for s in shooters]
    if len(set(labels)) < len(labels):
        raise ConfigError(f"--shooters: two shooters share a name ({', '.join(labels)}); rename a model folder")
    mains: list[Variant] = []
    others: list[Variant] = []
    for v in batch.variants:
        main = v.shooter if v.shooter in shooters else shooters[0]
        mains.append(dataclasses.replace(v, shooter=main, shooter_id=ids[main]))
        others += [
            dataclasses.replace(v, name=f"{v.name} [{label}]", shooter=s, shooter_id=ids[s], design=v.name)
            for s, label in zip(shooters, labels)
            if s != main
        ]
    return dataclasses.replace(batch, variants=tuple(mains + others), shooters=shooters)


def main_variants(batch: Batch) -> Batch:
    """The batch as the report's main sections see it: each design once, with its main shooter."""
    if not batch.shooters:
        return batch
    return dataclasses.replace(batch, variants=tuple(v for v in batch.variants if v.design is None))
