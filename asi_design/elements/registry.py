"""The registry of design element kinds: what plans may name in ``elements: [{kind: ...}]``.

Filled from the ``asi_design_element_types`` hook of every plugin, the first-party elements in
``plugins/`` included; elements registered in code with :func:`register_element_type` win over
plugins of the same kind.
"""

from __future__ import annotations

from typing import Any

from asi_design.core.errors import AsiDesignError
from asi_design.elements.types import ElementType
from asi_design.plugins.registry import PluginRegistry

__all__ = ["ELEMENT_TYPES", "get_element_type", "register_element_type"]


def _accept(item: Any) -> tuple[str, ElementType]:
    if not isinstance(item, ElementType):
        raise AsiDesignError(f"{type(item).__name__} is not an asi_design.elements.ElementType")
    return item.kind, item


ELEMENT_TYPES: PluginRegistry[ElementType] = PluginRegistry(
    "design element kind", hook="asi_design_element_types", kind="element", accept=_accept
)


def get_element_type(kind: str) -> ElementType:
    """The element type for ``kind``; :class:`UnknownNameError` with "did you mean" otherwise."""
    return ELEMENT_TYPES.get(kind)


def register_element_type(etype: ElementType, *, replace: bool = False) -> ElementType:
    """Register an element type in code (tests, notebooks); plugins use the hook instead."""
    return ELEMENT_TYPES.register(etype.kind, _accept(etype)[1], replace=replace)
