"""``asi-design validate PATH``: summary and every issue of a plan; exit 2 if any is an error.

It runs the design check every simulating command runs before it simulates
(:func:`~asi_design.world.check.design_check`: plan checks, design elements, spawn area,
reachability after elements), at the grid cell size given by ``--cell`` like theirs, and it
fails with the very line they refuse the plan with. Each issue shows its stable code
(``  [W302] walls: sealed region ...``; ``--json``: ``"code"``), listed in docs/usage.md.
"""

from __future__ import annotations

import argparse
import json
import sys

from asi_design.cli._common import add_cell_argument, add_plan_arguments, load_from_args
from asi_design.cli._gate import checked, fits_memory
from asi_design.core.diagnostics import issue
from asi_design.core.errors import PlanError
from asi_design.plan.checks import deferred_validation
from asi_design.plan.summary import summary

__all__ = ["format_report", "register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "validate",
        help="check a floor plan and summarise it",
        description="Read a floor plan, summarise it and list every error and warning: the "
        "checks evaluate, compare, batch, study and simulate run before they "
        "simulate. Exit status 0 when there is no error, 2 otherwise. --json "
        'prints one object {"summary", "issues", "ok"}; --quiet only the issues.',
    )
    add_plan_arguments(p)
    add_cell_argument(p.add_argument_group("simulation grid (for the reachability checks)"))
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        with deferred_validation():
            plan = load_from_args(args)
    except PlanError as exc:
        if args.json:
            unreadable = issue("F001", exc.where or "", exc.message)
            _print_json(args, {"summary": None, "issues": [unreadable.to_dict()], "ok": False})
        raise
    fits_memory(args, plan, cell=args.cell, fields=False, processes=1)  # before the check rasterises
    check = checked(plan, cell=args.cell)
    info = summary(plan)
    if args.json:
        _print_json(args, {"summary": info, "issues": [i.to_dict() for i in check.issues], "ok": check.ok})
    else:
        sys.stdout.write(format_report(info, list(check.issues), quiet=args.quiet))
    check.raise_for_errors()
    return 0


def _print_json(args: argparse.Namespace, obj: dict) -> None:
    sys.stdout.write(json.dumps(obj, indent=2) + "\n")
    args.json_printed = True


def format_report(info: dict, issues: list, *, quiet: bool = False) -> str:
    """A plain-text report: key facts (unless ``quiet``), then errors, then warnings (each
    ``  [code] where: message``), then the verdict."""
    lines = [] if quiet else _facts(info)
    errors = [i for i in issues if i.level == "error"]
    warnings = [i for i in issues if i.level == "warning"]
    for title, group in (("errors", errors), ("warnings", warnings)):
        if group:
            lines.append(f"{len(group)} {title if len(group) > 1 else title[:-1]}:")
            lines += [f"  [{i.code}] {i.where + ': ' if i.where else ''}{i.message}" for i in group]
    lines.append("OK" if not errors else f"INVALID: {len(errors)} error(s)")
    return "\n".join(lines) + "\n"


def _facts(info: dict) -> list[str]:
    lines = [f"{info['name']}  ({info['source'] or 'no file'})"]
    lines.append(
        f"  area            {info['area_m2']:.1f} m2, perimeter {info['perimeter_m']:.1f} m"
        + (f", {info['courtyards']} courtyard(s)" if info["courtyards"] else "")
        + (f", on {len(info['storeys'])} storeys" if "storeys" in info else "")
    )
    if "storeys" in info:
        lines += _building_facts(info)
    if "spaces" in info:
        lines.append(f"  spaces          {_spaces_text(info['spaces'])}")
    lines.append(f"  walls           {info['walls']} interior, {info['doors']} door(s)")
    ex = ", ".join(f"{e['id']}{' (entrance)' if e['entrance'] else ''} {e['width_m']:g} m" for e in info["exits"])
    lines.append(f"  exits           {len(info['exits'])}: {ex}")
    if info["hiding_places"]:
        hp = ", ".join(
            f"{h['id']} {h['area_m2']:.1f} m2 cap {h['capacity'] if h['capacity'] is not None else 'any'}"
            for h in info["hiding_places"]
        )
        lines.append(f"  hiding places   {len(info['hiding_places'])}: {hp}")
    else:
        lines.append("  hiding places   none")
    lines.append(f"  obstacles       {info['obstacles']}")
    if info["elements"]:
        lines.append(f"  elements        {len(info['elements'])}: {', '.join(info['elements'])}")
    lines.append(f"  occupants       {info['occupants']} (IBC limit {info['ibc_occupant_limit']})")
    sp = info.get("shooter_spawn")
    if sp:
        (cx, cy), (w, h) = sp["center"], sp["size"]
        lines.append(f"  shooter spawn   {w:g} x {h:g} m at ({cx:g}, {cy:g})")
    else:
        lines.append("  shooter spawn   none")
    lines.append(f"  fingerprint     {info['fingerprint']}")
    return lines


def _building_facts(info: dict) -> list[str]:
    """A building's storeys (lowest first) and stairs, one line each, under the plan's area."""
    lines = [f"  storeys         {len(info['storeys'])}:"]
    for s in info["storeys"]:
        name = s["id"] if s["name"] == s["id"] else f"{s['id']} ({s['name']})"
        exits = f"{len(s['exits'])} exit(s)" if s["exits"] else "no exits"
        lines.append(
            f"    {name}: elevation {s['elevation_m']:g} m, {s['area_m2']:.1f} m2, {s['occupants']} occupants, {exits}"
            + (", shooter spawn" if s["shooter_spawn"] else "")
        )
        if "spaces" in s:
            lines.append(f"      spaces: {_spaces_text(s['spaces'])}")
    if info["stairs"]:
        lines.append(f"  stairs          {len(info['stairs'])}:")
        for st in info["stairs"]:
            run = sum(f["length_m"] for f in st["flights"])
            lines.append(
                f"    {st['id']}: {st['kind']} {st['width_m']:g} m wide, storeys {' - '.join(st['storeys'])}, "
                f"{len(st['flights'])} flight(s), {run:.1f} m of flights"
            )
    else:
        lines.append("  stairs          none")
    return lines


def _spaces_text(sp: dict) -> str:
    """``6 IfcSpaces, 101.4 m2 of the 125.3 m2 floor; the model records 104.0 m2 for 6 (footprints 101.4 m2)``."""
    text = f"{sp['count']} IfcSpace(s), {sp['footprint_m2']:.1f} m2 of the {sp['floor_m2']:.1f} m2 floor"
    if sp["recorded_count"]:
        text += (
            f"; the model records {sp['recorded_m2']:.1f} m2 for {sp['recorded_count']}"
            f" (their footprints {sp['recorded_footprint_m2']:.1f} m2)"
        )
    return text
