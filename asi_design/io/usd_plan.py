"""OpenUSD floor plans (``.usda``, ``.usd``, ``.usdc``): read any stage, write labelled ones.

Conventions (``docs/formats.md``, "OpenUSD"):

- Roles are ``UsdSemantics.LabelsAPI`` labels in the taxonomy ``asi`` (:data:`ROLES`). Labels
  inherit down the hierarchy: tag ``/Plan/Walls/Exterior`` once and every mesh below it is an
  exterior wall. The nearest tagged ancestor wins.
- Ids and numbers are ``asi:`` attributes on the feature prim or an ancestor: ``asi:id``,
  ``asi:width``, ``asi:at`` (a stage-space point, used while it lies on the prim's footprint, so
  moving a box in an editor moves the exit), ``asi:meta`` (JSON), ``asi:capacity``,
  ``asi:protected``, ``asi:blocks_shooter|occupants|sight``, ``asi:kind``, ``asi:active_after``.
  Plan-level ones sit on the default prim: ``asi:name``, ``asi:occupants``,
  ``asi:exterior_thickness``, ``asi:interior_thickness``, ``asi:floor_elevation``,
  ``asi:elements`` (JSON list of ``{"kind": ..., params}``). Lengths are in stage units, like
  every other length in the stage, and converted with ``metersPerUnit``. An ``asi:id`` on an
  Xform makes all gprims below it one feature.
- Geometry is any gprim with its world transform. Y-up stages are turned z-up by a +90 degree
  rotation about x, ``(x, y, z)_yup -> (x, -z, y)_zup``, which keeps handedness (a plan seen from
  above in a Y-up viewer looks the same after conversion). Walls are cut 1.2 m above the storey
  floor; everything else is its footprint (projection onto the floor).
- Foreign stages without ``asi`` labels are read through fallbacks, in this order: ``class``
  taxonomy labels, ``ifc:class`` attributes, legacy ``semantic:*:params:semanticData``
  attributes, prim names. ``FloorPlan.provenance`` says which rule tagged each prim. Their ids,
  rooms (``IfcSpace``) and fallbacks for what they lack (spawn, occupants) are in
  :mod:`._usd_foreign`.

- A building is a stage with ``storey`` prims (``asi`` label), each holding one storey's
  features as a one-storey stage's default prim holds them, translated up by its
  ``asi:elevation``, and ``stair`` prims whose meshes' shadow is the stair's footprint, with
  ``asi:id``, ``asi:storeys``, ``asi:width``, ``asi:riser``/``asi:tread`` or ``asi:slope``,
  ``asi:landing``. It reads as a YAML building does: the plan
  :func:`~asi_design.plan.building.compose` makes of the storeys and stairs. A stage without
  storey prims is one storey, read as above.

Tagging and geometry live in :mod:`._usd_read`, turning them into a plan in
:mod:`._usd_assemble`, writing in :mod:`._usd_write`; all import pxr, so this module is only
imported when a USD file is touched.
"""

from __future__ import annotations

from pathlib import Path

from pxr import Tf  # the loader registry imports this module only when a USD file is read

from asi_design.core.errors import AsiDesignError, PlanFormatError
from asi_design.io._ifc_sidecar import read_sidecar
from asi_design.io._native_output import as_warnings, native_stderr
from asi_design.io._usd_assemble import assemble, assemble_building
from asi_design.io._usd_foreign import apply_options
from asi_design.io._usd_read import (
    CUT_HEIGHT,
    ROLES,
    STRUCTURE,
    TAXONOMY,
    StageReader,
    collect,
    open_stage,
    stage_notes,
    structure,
    tf_reason,
)
from asi_design.io._usd_write import WALL_HEIGHT, write_usd
from asi_design.io.registry import Loader
from asi_design.plan.checks import require_valid
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.spawn import with_default_spawn

__all__ = ["CUT_HEIGHT", "LOADER", "ROLES", "STRUCTURE", "TAXONOMY", "WALL_HEIGHT", "read_usd", "write_usd"]


def read_usd(
    path: str | Path,
    *,
    entrance: str | None = None,
    hiding_spaces=None,
    hiding_usage=None,
    sidecar: str | Path | None = None,
) -> FloorPlan:
    """Read a floor plan from a USD stage; raises :class:`PlanFormatError` naming the file.

    Args:
        entrance: exit id (or ``ifc:Name``) to make the main entrance.
        hiding_spaces, hiding_usage: rooms (``IfcSpace`` prims) to use as hiding places, by name
            or by a word of their usage, as for IFC.
        sidecar: a sidecar YAML (entrance, occupants, hiding_places, shooter_spawn).

    A stage without a shooter spawn gets the default square inside the main entrance, with a
    warning that shows it (:func:`~asi_design.plan.spawn.with_default_spawn`).

    A building stage (``storey`` prims) gives the composed plan of its storeys and stairs, as a
    YAML building does; the options above choose among a foreign stage's doors and rooms, so
    they are refused for one.
    """
    path = Path(path)
    car = read_sidecar(sidecar) if sidecar else None
    try:
        with native_stderr() as printed:  # the USD parser warns on stderr itself; those become plan warnings
            reader = StageReader(open_stage(path), path)
            storeys, stairs, elevators = structure(reader)
            if storeys:
                _refuse_options(path, len(storeys), entrance, hiding_spaces, hiding_usage, sidecar)
                composed = assemble_building(reader, storeys, stairs, elevators)
            else:
                features, notes = collect(reader)
        if storeys:  # the stage's own findings go on the composed plan, as a YAML building's would
            found = tuple(stage_notes(reader) + as_warnings(printed, "USD parser"))
            return require_valid(composed.replace(provenance=composed.provenance + found), str(path))
        plan, spaces = assemble(reader, features, notes + as_warnings(printed, "USD parser"))
    except Tf.ErrorException as exc:  # USD refused to evaluate something the file says (an xformOp's type)
        raise PlanFormatError(f"USD cannot evaluate the stage: {tf_reason(exc, path)}", path=str(path)) from None
    except AsiDesignError:
        raise
    except (TypeError, AttributeError, ValueError, IndexError) as exc:  # a value of a type the schema does not allow
        raise PlanFormatError(
            f"not a readable USD stage: {type(exc).__name__}: {' '.join(str(exc).split())} "
            "(an attribute of the wrong type?)",
            path=str(path),
        ) from exc
    as_tuple = lambda v: (v,) if isinstance(v, str) else tuple(v or ())
    plan = apply_options(
        plan,
        spaces,
        path=str(path),
        entrance=entrance,
        hiding_spaces=as_tuple(hiding_spaces),
        hiding_usage=as_tuple(hiding_usage),
        sidecar=car,
    )
    return require_valid(with_default_spawn(plan, warn=True), str(path))


def _refuse_options(path: Path, storeys: int, entrance, hiding_spaces, hiding_usage, sidecar) -> None:
    """Options that pick a foreign stage's entrance and hiding rooms mean nothing for a building stage.

    Ours label every exit and hiding place already, and which storey an option's exit or room
    would be looked for on is not something one flag can say.
    """
    flags = (("--entrance", entrance), ("--hiding-space", hiding_spaces), ("--hiding-usage", hiding_usage))
    given = [flag for flag, v in (*flags, ("--sidecar", sidecar)) if v]
    if given:
        raise PlanFormatError(
            f"{', '.join(given)} {'is' if len(given) == 1 else 'are'} for one-storey stages; this one is a "
            f"building of {storeys} storey{'s' if storeys != 1 else ''} (label its features with asi labels instead)",
            path=str(path),
        )


LOADER = Loader(
    name="usd",
    suffixes=(".usda", ".usd", ".usdc"),
    read=read_usd,
    write=write_usd,
    description="OpenUSD stage; roles from UsdSemantics labels (taxonomy 'asi') or foreign fallbacks",
    options=("entrance", "hiding_spaces", "hiding_usage", "sidecar"),
)
