"""The pluggy hook specifications every asi-design plugin implements a subset of.

A plugin is a module (or object) registered through the ``asi_design`` entry-point group::

    [project.entry-points.asi_design]
    bollards = "asi_design_bollards"

whose functions are marked with :data:`hookimpl` and named like the specs below. Every hook
takes no arguments and returns a list, so a plugin is pure declaration: importing it must not
do work, and the plugin manager can call each plugin's hooks on its own and blame the right
one when something raises (see :mod:`asi_design.plugins`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:  # pragma: no cover
    from asi_design.elements import ElementType
    from asi_design.io import Loader
    from asi_design.plugins import Metric

__all__ = [
    "PROJECT",
    "hookspec",
    "hookimpl",
    "asi_design_element_types",
    "asi_design_layout_loaders",
    "asi_design_metrics",
    "asi_design_shooter_policies",
]

PROJECT = "asi_design"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def asi_design_element_types() -> list["ElementType"]:
    """Design element types this plugin provides.

    Returns:
        :class:`asi_design.elements.ElementType` objects; each ``kind`` must be unique across
        all installed plugins (the first one loaded wins, the other plugin is reported broken).
    """


@hookspec
def asi_design_layout_loaders() -> list["Loader"]:
    """Floor-plan file formats this plugin reads (and maybe writes).

    Returns:
        :class:`asi_design.io.Loader` objects; they are added to ``asi_design.io.LOADERS``
        with :func:`asi_design.io.register_loader`. Built-in formats keep their suffixes.
    """


@hookspec
def asi_design_metrics() -> list["Metric"]:
    """Per-episode metrics this plugin computes.

    Returns:
        :class:`asi_design.plugins.Metric` objects (or ``(name, function, description)``
        tuples). ``function(record) -> float`` receives one episode record of the simulator.
    """


@hookspec
def asi_design_shooter_policies() -> list[tuple[str, Callable[..., Any]]]:
    """Shooter policies this plugin provides, as ``(name, factory)`` pairs.

    ``factory(**options)`` returns a policy object the simulator can drive; what that object
    must offer is defined by ``asi_design.shooters``.
    """
