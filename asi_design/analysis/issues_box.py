"""What the design check said, at the top of a report: forced errors in a box, warnings below it.

Every simulating command runs the design check (:func:`asi_design.world.check.design_check`)
first and keeps what it found on each :class:`~asi_design.runs.variant.Variant` (``issues``). A
plan with errors is refused unless ``--force``; a forced report must not look like a normal one,
so its errors come first, framed, and ``results.json`` carries them too. Warnings (a plan with no
hiding places, sealed shafts, values a loader filled in) follow in a plain box, so the reader
knows what the numbers rest on. Each line starts with the issue's stable code (docs/usage.md,
"Diagnostic codes"), as ``validate`` prints it.
"""

from __future__ import annotations

from typing import Any

from asi_design.analysis.document import Doc
from asi_design.runs.variant import Batch

__all__ = ["issues_box", "issues_json"]


def _grouped(batch: Batch, level: str) -> list[tuple[str, list[str]]]:
    """(variant names, lines) per distinct list of issues: a study's 22 configurations share one."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for v in batch.variants:
        lines = tuple(
            f"{i.code} `{i.where}`: {i.message}" if i.where else f"{i.code} {i.message}"
            for i in v.issues
            if i.level == level
        )
        if lines:
            groups.setdefault(lines, []).append(v.name)
    return [(", ".join(names), list(lines)) for lines, names in groups.items()]


def issues_box(doc: Doc, batch: Batch) -> None:
    """Add the design check's errors (a red box) and warnings (a plain box) of ``batch`` to ``doc``."""
    single = len(batch.variants) == 1
    for level, kind in (("error", "error"), ("warning", "note")):
        for names, lines in _grouped(batch, level):
            n = len(lines)
            whose = "" if single else f" ({names})"
            if level == "error":
                title = (
                    f"This plan failed the design check{whose} with {n} error{'s' if n > 1 else ''} and was "
                    "simulated anyway (--force); its numbers describe a plan asi-design validate rejects."
                )
            else:
                title = f"Design check{whose}: {n} warning{'s' if n > 1 else ''}."
            doc.box(title, lines, kind=kind)


def issues_json(batch: Batch) -> dict[str, Any]:
    """``{"design_check": {variant: {"errors": [...], "warnings": [...]}}}`` when any variant has issues, else ``{}``."""
    out = {}
    for v in batch.variants:
        if v.issues:
            out[v.name] = {
                "errors": [i.to_dict() for i in v.issues if i.level == "error"],
                "warnings": [i.to_dict() for i in v.issues if i.level == "warning"],
            }
    return {"design_check": out} if out else {}
