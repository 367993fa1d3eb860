"""One USD file holding a search's designs as a ``variantSet``: the baseline and the top designs, switchable.

``designs.usda`` has one prim, ``/Designs``, with a variant set ``design``: each variant
references that design's own plan file (``designs/<name>.usda``, written by
:func:`asi_design.io.registry.save_plan`), so usdview, Omniverse or any USD tool shows one design
at a time and switches between them in the variant menu. The references are relative to the
file, so the report folder can be moved or zipped whole.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from pxr import Sdf, Usd, UsdGeom

from asi_design.core.errors import PlanFormatError
from asi_design.core.files import atomic_output

__all__ = ["VARIANT_SET", "write_design_variants"]

VARIANT_SET = "design"


def write_design_variants(path: str | Path, designs: Mapping[str, str | Path], *, default: str) -> Path:
    """Write ``path``: ``/Designs`` with a variant per entry of ``designs`` (name -> plan .usda).

    Args:
        designs: variant names (``baseline``, ``design-1``...) in menu order, each to its plan file.
        default: the variant selected when the file opens.

    Raises:
        PlanFormatError: a name is not a valid variant name, or the file cannot be written.
    """
    path = Path(path)
    if default not in designs:
        raise PlanFormatError(f"default variant {default!r} is not among the designs", path=str(path))
    with atomic_output(path) as tmp:
        stage = Usd.Stage.CreateNew(str(tmp))
        UsdGeom.SetStageMetersPerUnit(stage, 1.0)
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
        prim = UsdGeom.Xform.Define(stage, "/Designs").GetPrim()
        stage.SetDefaultPrim(prim)
        vset = prim.GetVariantSets().AddVariantSet(VARIANT_SET)
        for name, plan_file in designs.items():
            if not Sdf.Path.IsValidIdentifier(name.replace("-", "_")):
                raise PlanFormatError(f"{name!r} is not a valid variant name", path=str(path))
            vset.AddVariant(name)
            vset.SetVariantSelection(name)
            rel = os.path.relpath(Path(plan_file).resolve(), path.parent.resolve())
            with vset.GetVariantEditContext():
                prim.GetReferences().AddReference(Path(rel).as_posix())
        vset.SetVariantSelection(default)
        if not stage.GetRootLayer().Save():
            raise PlanFormatError("cannot write the designs' variant set", path=str(path))
    return path
