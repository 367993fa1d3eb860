"""What a design changes, found on the plans and drawn in the reserved accent colour.

:func:`plan_changes` lists what a variant adds or alters against the baseline (design elements,
exits added or blocked, doors widened); :func:`draw_changes` draws them on a plan view in
:data:`~asi_design.drawing.palette.ACCENT`, the one colour nothing else on a plan uses, so a
reader finds the change at a glance (evaluate's, compare's and the search's plan figures).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from matplotlib.patches import Patch
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from asi_design.drawing.palette import ACCENT, ACCENT_LABEL
from asi_design.drawing.plan_view import OVERLAY_ZORDER, add_geom
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan

__all__ = ["Change", "accent_handle", "draw_changes", "element_changes", "plan_changes"]


@dataclass(frozen=True)
class Change:
    """One thing a variant changes against the baseline, where it is on the plan."""

    label: str
    geometry: BaseGeometry


def plan_changes(
    base: FloorPlan, variant: FloorPlan, *, base_blocked: Sequence[str] = (), blocked: Sequence[str] = ()
) -> list[Change]:
    """What ``variant`` (blocking ``blocked``) changes against ``base`` (blocking ``base_blocked``):
    obstacles it adds (its design elements, built), exits it adds or blocks, doors whose width
    differs. Both plans are taken with their elements applied.
    """
    a, b = apply_elements(base), apply_elements(variant)
    out: list[Change] = []
    have = [o.area for o in a.obstacles]
    for o in b.obstacles:
        if not any(o.area.equals_exact(g, 1e-6) or o.area.symmetric_difference(g).area < 1e-6 for g in have):
            out.append(Change(o.kind.replace("_", " "), o.area))
    base_exits = {e.id for e in a.exits}
    for e in b.exits:
        if e.id not in base_exits:
            out.append(Change(f"new exit {e.id}", Point(e.at).buffer(max(e.width / 2, 0.4))))
        elif e.id in blocked and e.id not in base_blocked:
            out.append(Change(f"{e.id} blocked", Point(e.at).buffer(0.6)))
    widths = {(round(d.at[0], 3), round(d.at[1], 3)): d.width for d in a.doors}
    for d in b.doors:
        w = widths.get((round(d.at[0], 3), round(d.at[1], 3)))
        if w is not None and abs(w - d.width) > 1e-6:
            out.append(Change(f"door {d.width:g} m", Point(d.at).buffer(max(d.width / 2, 0.4))))
    return out


def draw_changes(ax, changes: Sequence[Change], *, legend: bool = True) -> None:
    """Each change on a plan view's axes, filled and outlined in :data:`ACCENT` above the plan's
    overlays, and (``legend``) its legend entry in the panel's corner."""
    if not changes:
        return
    for c in changes:
        add_geom(
            ax,
            c.geometry.buffer(0.2),
            facecolor=ACCENT,
            edgecolor=ACCENT,
            linewidth=1.2,
            alpha=0.6,
            zorder=OVERLAY_ZORDER + 2,
        )
    if legend:
        ax.legend(handles=[accent_handle()], loc="lower left", fontsize=7, frameon=True, framealpha=0.85)


def accent_handle(label: str = ACCENT_LABEL) -> Patch:
    """The legend entry of the changes :func:`draw_changes` draws, for a figure's own legend."""
    return Patch(facecolor=ACCENT, edgecolor=ACCENT, alpha=0.6, label=label)


def element_changes(plan: FloorPlan, *, blocked: Sequence[str] = ()) -> list[Change]:
    """What ``plan``'s own design elements (and ``blocked`` exits) add to the bare plan: in a report
    of one design, the elements are the change its architect made, so evaluate's plan figures and
    replay draw them in the accent as compare's do a variant's.

    The plan may have had its elements applied already (a batch's variants have): the elements'
    own geometry is what they build on the plan without its obstacles.
    """
    out: list[Change] = []
    if plan.elements:
        built = apply_elements(plan.replace(obstacles=(), provenance=()))
        out = [Change(o.kind.replace("_", " "), o.area) for o in built.obstacles]
    by_id = {e.id: e for e in plan.exits}
    out += [Change(f"{x} blocked", Point(by_id[x].at).buffer(0.6)) for x in blocked if x in by_id]
    return out
