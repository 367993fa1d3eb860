"""Design elements: the contract plugins implement, their registry, and the stage that applies them.

:mod:`~asi_design.elements.types` is the contract (:class:`ElementType`, :class:`Param`,
:class:`ElementResult`), :mod:`~asi_design.elements.registry` the kinds plugins provide, and
:mod:`~asi_design.elements.apply` the pipeline stage ``FloorPlan -> FloorPlan``.
"""

from asi_design.elements.apply import apply_element, apply_elements, element_issues
from asi_design.elements.registry import ELEMENT_TYPES, get_element_type, register_element_type
from asi_design.elements.types import PARAM_TYPES, REQUIRED, ElementResult, ElementType, Param, param

__all__ = [
    "ELEMENT_TYPES",
    "PARAM_TYPES",
    "REQUIRED",
    "ElementResult",
    "ElementType",
    "Param",
    "apply_element",
    "apply_elements",
    "element_issues",
    "get_element_type",
    "param",
    "register_element_type",
]
