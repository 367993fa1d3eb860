"""Plugins: entry points in the ``asi_design`` group, their pluggy hooks, and what broke.

Plugin authors need :data:`hookimpl`; the hooks are in :mod:`asi_design.plugins.hookspecs`,
the manager in :mod:`asi_design.plugins.manager` and the registry every extended stage owns in
:mod:`asi_design.plugins.registry`. See ``docs/plugins.md``.
"""

from asi_design.plugins.hookspecs import HOOKS, hookimpl, hookspec
from asi_design.plugins.manager import (
    DISABLE_ENV,
    GROUP,
    PluginInfo,
    disable_plugins,
    get_plugin_manager,
    plugin_infos,
    reset_plugins,
)
from asi_design.plugins.registry import PluginRegistry

__all__ = [
    "DISABLE_ENV",
    "GROUP",
    "HOOKS",
    "PluginInfo",
    "PluginRegistry",
    "disable_plugins",
    "get_plugin_manager",
    "hookimpl",
    "hookspec",
    "plugin_infos",
    "reset_plugins",
]
