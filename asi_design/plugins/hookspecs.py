"""The pluggy hook specifications every asi-design plugin implements a subset of.

A plugin is a module (or object) registered through the ``asi_design`` entry-point group::

    [project.entry-points.asi_design]
    bollards = "asi_design_bollards"

whose functions are marked with :data:`hookimpl` and named like the specs below. Every hook
takes no arguments and returns a list, so a plugin is pure declaration: importing it must not
do work, and the plugin manager can call each plugin's hooks on its own and blame the right
one when something raises. Each hook is asked by the stage that owns what it returns (see
``docs/architecture.md``); this module names them and knows none of those types.
"""

from __future__ import annotations

from typing import Any

import pluggy

__all__ = [
    "HOOKS",
    "PROJECT",
    "asi_design_element_types",
    "asi_design_layout_loaders",
    "asi_design_metrics",
    "asi_design_shooter_policies",
    "hookimpl",
    "hookspec",
]

PROJECT = "asi_design"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def asi_design_element_types() -> list[Any]:
    """Design element types this plugin provides.

    Returns:
        :class:`asi_design.elements.ElementType` objects, asked for by
        :mod:`asi_design.elements.registry`. A ``kind`` another plugin already provides is
        refused on its own, with a warning naming both providers; the plugin's other elements
        stay usable.
    """


@hookspec
def asi_design_layout_loaders() -> list[Any]:
    """Floor-plan file formats this plugin reads (and maybe writes).

    Returns:
        :class:`asi_design.io.Loader` objects, asked for by :mod:`asi_design.io.registry` when
        a file's suffix is not a built-in one. Built-in formats keep their suffixes.
    """


@hookspec
def asi_design_metrics() -> list[Any]:
    """Per-run metrics this plugin computes.

    Returns:
        :class:`asi_design.runs.Metric` objects (or ``(name, function, description[, unit])``
        tuples), asked for by :mod:`asi_design.runs.metrics`. ``function(context) -> float``
        receives a :class:`asi_design.runs.RunContext`: the plan as simulated, its grid and
        navigation fields, the simulation configuration and the episode record. Every run of
        ``evaluate``, ``compare``, ``batch`` and ``study`` computes it.
    """


@hookspec
def asi_design_shooter_policies() -> list[tuple[str, Any]]:
    """Shooter policies this plugin provides, as ``(name, factory)`` pairs.

    ``factory(**options)`` returns an object with ``act(obs, state) -> int[E]`` (see
    :class:`asi_design.shooters.Shooter`); asked for by :mod:`asi_design.shooters.registry`.
    """


HOOKS: tuple[str, ...] = (
    "asi_design_element_types",
    "asi_design_layout_loaders",
    "asi_design_metrics",
    "asi_design_shooter_policies",
)
"""Every hook name, for the manager's "did you mean" on a misspelled implementation."""
