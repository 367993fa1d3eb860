"""Writing a plan as YAML, in metres: what ``convert`` and the generator's plans become.

A one-storey plan is written as format 1; a plan composed from a building
(:func:`~asi_design.plan.building.compose`) as format 2, its storeys and stairs
(``FloorPlan.to_dict`` gives either).

Points and rings are written on one line each, so the file reads like one written by hand, and a
written plan reads back equal (``asi_design.plan.diff.plan_differences`` finds nothing).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from asi_design.core.canonical import NonFiniteError, plain
from asi_design.core.errors import PlanError, PlanFormatError
from asi_design.core.files import atomic_output
from asi_design.plan.floorplan import FloorPlan

__all__ = ["BUILDING_FORMAT", "FORMAT_VERSION", "write_yaml", "write_yaml_file"]

FORMAT_VERSION = 1
"""``asi_layout`` of a one-storey plan."""
BUILDING_FORMAT = 2
"""``asi_layout`` of a building: storeys and the stairs between them."""


def _plan_data(plan: FloorPlan) -> dict[str, Any]:
    """``plan.to_dict()`` as YAML-ready data: numpy numbers made Python ones, tuples lists.

    A NaN or infinity would not read back (the reader refuses them), so it is refused here, at
    its key path, rather than written.
    """
    try:
        return plain(plan.to_dict(), finite=True)
    except NonFiniteError as exc:
        raise PlanFormatError(f"cannot write the non-finite number {exc.value!r}", where=exc.where or None) from None
    except TypeError as exc:  # element parameters a plugin put there that are not plain data
        raise PlanFormatError(f"cannot write this plan as YAML: {exc}") from None


class _Dumper(yaml.SafeDumper):
    """Writes points and rings on one line each: ``[[0.0, 0.0], [20.0, 0.0], ...]``."""


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    def flat(x: Any) -> bool:
        return isinstance(x, (int, float, str, bool)) or x is None

    flow = all(flat(x) for x in data) or all(isinstance(x, list) and all(flat(y) for y in x) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=bool(data) and flow)


def _represent_dict(dumper: yaml.SafeDumper, data: dict) -> yaml.Node:
    def short(x: Any) -> bool:
        return not isinstance(x, (dict, list)) or (
            isinstance(x, list) and all(not isinstance(y, (dict, list)) for y in x)
        )

    flow = bool(data) and all(short(v) for v in data.values()) and len(repr(data)) < 100
    return dumper.represent_mapping("tag:yaml.org,2002:map", data, flow_style=flow)


_Dumper.add_representer(dict, _represent_dict)
_Dumper.add_representer(list, _represent_list)


def write_yaml_file(plan: FloorPlan, path: Path) -> None:
    """Write ``plan`` to ``path`` as it is (the loader's writer; :func:`write_yaml` makes it atomic)."""
    data = _plan_data(plan)
    text = yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=110)
    version = data.get("asi_layout", FORMAT_VERSION)
    what = "floor plan" if version == FORMAT_VERSION else f"building of {len(data.get('storeys', ()))} storeys"
    header = f"# {' '.join(plan.name.split())}: asi-design {what}, format {version}, lengths in metres\n"
    Path(path).write_text(header + text, encoding="utf-8")


def write_yaml(plan: FloorPlan, path: str | Path) -> Path:
    """Write ``plan`` as YAML (format 1, or 2 for a building) in metres; the file appears only once fully written."""
    p = Path(path)
    try:
        with atomic_output(p) as tmp:
            write_yaml_file(plan, tmp)
    except PlanError as exc:
        raise exc.located(path=str(p)) from exc
    return p
