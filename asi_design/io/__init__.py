"""Reading and writing floor plans: the only place that imports pxr, ifcopenshell, yaml or msgspec.

``load_plan(path)`` picks a loader by file suffix (:mod:`asi_design.io.registry`),
``save_plan(plan, path)`` a writer. YAML (:mod:`~asi_design.io.yaml_plan`), OpenUSD
(:mod:`~asi_design.io.usd_plan`) and IFC (:mod:`~asi_design.io.ifc_plan`) ship; batch files are
read by :mod:`~asi_design.io.batch_file`.
"""

from asi_design.io.registry import BUILTIN_SUFFIXES, LOADERS, Loader, load_plan, loader_for, register_loader, save_plan

__all__ = ["BUILTIN_SUFFIXES", "LOADERS", "Loader", "load_plan", "loader_for", "register_loader", "save_plan"]
