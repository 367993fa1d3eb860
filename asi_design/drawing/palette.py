"""The colours asi-design draws with that carry a meaning of their own.

:data:`ACCENT` is reserved for *what a design changes*: the design elements a variant adds, the
exits it adds or blocks, the doors it widens. Nothing else on a plan uses it, so a reader finds
the change at a glance; the search's figures and compare's plan panels draw changes in it, with
a legend entry. Strong blue, Okabe & Ito's colour-blind safe ``#0072B2``, darkened a little so a
thin wall stub still shows against the floor.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from matplotlib.patches import Patch
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from asi_design.drawing.plan_view import OVERLAY_ZORDER, add_geom
from asi_design.elements.apply import apply_elements
from asi_design.plan.floorplan import FloorPlan

__all__ = ["ACCENT", "ACCENT_LABEL", "Change", "draw_changes", "plan_changes"]

ACCENT = "#0050d0"
ACCENT_LABEL = "the design's change"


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
        handle = Patch(facecolor=ACCENT, edgecolor=ACCENT, alpha=0.6, label=ACCENT_LABEL)
        ax.legend(handles=[handle], loc="lower left", fontsize=6.5, frameon=True, framealpha=0.85)
