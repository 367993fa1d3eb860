"""Drawing a plan on matplotlib axes: what an architect checks before trusting a simulation.

:func:`draw_plan` draws a :class:`~asi_design.plan.floorplan.FloorPlan` onto any matplotlib axes
and returns the artists it made, so callers can overlay grids, distance fields or shooter
trajectories on the same axes (draw them at ``zorder=OVERLAY_ZORDER`` to sit above the floor
and below the walls). Walls, doors with their swing, exits with outward arrows, hiding places,
obstacles and design elements in their own styles, labels that stay inside the view, a scale
bar and a north arrow. :mod:`asi_design.drawing.render` makes a whole figure of it and writes it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from matplotlib.lines import Line2D
from matplotlib.patches import FancyArrow, Patch, PathPatch, Rectangle
from matplotlib.path import Path as MplPath
from matplotlib.text import Text
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from asi_design.drawing.palette import COLOURS
from asi_design.plan.floorplan import Exit, FloorPlan
from asi_design.plan.geometry import opening_rectangle

__all__ = ["OVERLAY_ZORDER", "Overlay", "PlanArtists", "add_geom", "draw_plan", "figure_size"]


#: A callable that draws on top of a plan: ``overlay(ax, artists)``; may append legend handles.
Overlay = Callable[[Axes, "PlanArtists"], None]


#: Draw overlays (grids, heat maps, trajectories) at this zorder: above floor and rooms, below walls.
OVERLAY_ZORDER = 2.5


_Z = {
    "floor": 0.0,
    "hiding": 1.0,
    "obstacle": 2.0,
    "spawn": 2.2,
    "interior": 3.0,
    "element": 3.05,
    "door": 3.1,
    "exterior": 4.0,
    "exit": 4.5,
    "label": 6.0,
}
_C = {  # the palette's colours under the names this module draws by
    "floor": COLOURS["floor"],
    "exterior": COLOURS["wall"],
    "interior": COLOURS["interior_wall"],
    "door": COLOURS["door"],
    "exit": COLOURS["exit"],
    "entrance": COLOURS["entrance"],
    "blocked": COLOURS["blocked_exit"],
    "hiding": COLOURS["hiding"],
    "hiding_fill": COLOURS["hiding_fill"],
    "obstacle_solid": COLOURS["obstacle_solid"],
    "obstacle_clear": COLOURS["obstacle"],
    "spawn": COLOURS["spawn"],
    "shooter_only": COLOURS["shooter"],
}
_SPAWN_FILL = (*to_rgb(_C["spawn"]), 0.08)


#: Obstacle kinds of plain furniture and columns (plan files, the generator), drawn by their flags.
#: Every other kind (a design element's, or one a plan file names) is drawn with its own legend entry.
_PLAIN_KINDS = ("obstacle", "desk")

#: How design elements' obstacles are drawn, by the obstacle ``kind`` their plugin gives, with
#: their legend label. Kinds not listed here are drawn by their blocking flags, labelled by kind.
_ELEMENT_STYLE: dict[str, tuple[dict[str, Any], str]] = {
    "wing_wall": ({"facecolor": "#8c564b", "edgecolor": "#8c564b", "linewidth": 0.9}, "wing wall"),
    "corridor_bend": ({"facecolor": "#0f766e", "edgecolor": "#0f766e", "linewidth": 0.9}, "corridor bend"),
    "glazed_partition": (
        {"facecolor": "#a6d8f5", "edgecolor": "#4aa3df", "linewidth": 1.4},
        "glazed partition (stops people, not sight)",
    ),
    "lock": (
        {"facecolor": "#fff1dc", "edgecolor": _C["shooter_only"], "hatch": "xxxx", "linewidth": 0.6},
        "lockable door (locks against the shooter)",
    ),
    "bollard": ({"facecolor": "#303030", "edgecolor": "#303030", "linewidth": 0.5}, "bollard (see-through)"),
}


@dataclass(frozen=True, kw_only=True)
class PlanArtists:
    """What :func:`draw_plan` put on the axes.

    Attributes:
        texts: label artists by feature id (``exit-1``, ``entrance``, ``hide-2``, ``spawn``).
        legend_handles: one proxy artist per kind of thing drawn, in legend order; overlays
            append theirs before the legend is made.
        extent: the view limits ``(xmin, xmax, ymin, ymax)`` in metres.
    """

    texts: Mapping[str, Text]
    legend_handles: list[Any] = field(default_factory=list)
    extent: tuple[float, float, float, float] = (0.0, 1.0, 0.0, 1.0)


def draw_plan(ax: Axes, plan: FloorPlan, *, labels: bool = True, decorations: bool = True) -> PlanArtists:
    """Draw ``plan`` on ``ax`` in metres with equal aspect.

    Design elements are drawn from the obstacles they produced (wing walls, glazed partitions,
    lock bands, bollards, each in its own style and legend entry), so pass the plan after
    :func:`asi_design.elements.apply_elements`; an unapplied plan shows only its own geometry
    (:func:`render_plan` applies them itself).

    Args:
        ax: any matplotlib axes; its limits and aspect are set to frame the plan.
        plan: the plan to draw.
        labels: label exits, the entrance, hiding places (id and capacity) and the spawn.
        decorations: draw a scale bar and a north arrow in free corners of the margin. Turn
            off for small multiples.

    Returns:
        The label artists and legend handles, so overlays and tests can find them.
    """
    margin = _margin(plan)
    xmin, ymin, xmax, ymax = plan.outline.bounds
    extent = (xmin - margin, xmax + margin, ymin - margin, ymax + margin)
    unit = _unit(plan)

    _add_geom(ax, plan.inner_floor, facecolor=_C["floor"], edgecolor="none", zorder=_Z["floor"])
    for h in plan.hiding_places:
        _add_geom(
            ax,
            h.area,
            facecolor=_C["hiding_fill"],
            edgecolor=_C["hiding"],
            hatch="///",
            linewidth=0.8,
            zorder=_Z["hiding"],
        )
    for o in plan.obstacles:
        if o.kind not in _PLAIN_KINDS:
            _add_geom(ax, o.area, zorder=_Z["element"], **_element_style(o)[0])
            continue
        if not o.blocks_occupants:  # a locking door: only the shooter is stopped
            _add_geom(
                ax,
                o.area,
                facecolor="none",
                edgecolor=_C["shooter_only"],
                linestyle=(0, (2, 1)),
                linewidth=1.0,
                zorder=_Z["obstacle"],
            )
            continue
        _add_geom(
            ax,
            o.area,
            facecolor=_C["obstacle_solid"] if o.blocks_sight else _C["obstacle_clear"],
            edgecolor="#444444",
            linewidth=0.4,
            zorder=_Z["obstacle"],
        )
    if plan.shooter_spawn is not None:
        _add_geom(
            ax,
            plan.shooter_spawn.polygon,
            facecolor=_SPAWN_FILL,
            edgecolor=_C["spawn"],
            linestyle=(0, (4, 2)),
            linewidth=1.3,
            zorder=_Z["spawn"],
        )
    _add_geom(
        ax,
        plan.interior_walls,
        facecolor=_C["interior"],
        edgecolor=_C["interior"],
        linewidth=0.3,
        zorder=_Z["interior"],
    )
    _add_geom(
        ax,
        plan.exterior_walls,
        facecolor=_C["exterior"],
        edgecolor=_C["exterior"],
        linewidth=0.3,
        zorder=_Z["exterior"],
    )
    _draw_doors(ax, plan)
    for e in plan.exits:
        _draw_exit_mark(ax, plan, e, unit)

    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)

    texts: dict[str, Text] = {}
    if plan.levels:  # a building on one sheet: name each storey and each stair flight
        _label_levels(ax, plan, unit)
    if labels:
        texts.update(_label_exits(ax, plan, unit))
        texts.update(_label_hiding(ax, plan))
        if plan.shooter_spawn is not None:
            (cx, cy), (_w, h) = plan.shooter_spawn.center, plan.shooter_spawn.size
            texts["spawn"] = ax.text(
                cx,
                cy - h / 2 + 0.3,
                "shooter\nspawn",
                ha="center",
                va="bottom",
                fontsize=7,
                color=_C["spawn"],
                zorder=_Z["label"],
                linespacing=0.9,
            )
        extent = _fit_texts(ax, texts.values(), extent, pad=0.3 * unit)
    if decorations:
        _draw_decorations(ax, plan, extent, unit, list(texts.values()))
    return PlanArtists(texts=texts, legend_handles=_legend_handles(plan), extent=extent)


def _label_levels(ax: Axes, plan: FloorPlan, unit: float) -> None:
    """Each storey's name and elevation above it, each flight's stair and storeys below it."""
    for lv in plan.levels:
        x0, _y0, x1, y1 = lv.bounds
        ax.text(
            (x0 + x1) / 2,
            y1 + 0.4 * unit,
            f"{lv.name}  (+{lv.elevation:g} m)",
            ha="center",
            va="bottom",
            fontsize=8,
            fontweight="bold",
            color="#333333",
            zorder=_Z["label"],
        )
    for fl in plan.flights:
        x0, y0, x1, _y1 = fl.corridor.bounds
        ax.text(
            (x0 + x1) / 2,
            y0 - 0.5 * unit,
            f"{fl.kind} {fl.stair}: {fl.lower} - {fl.upper}",
            ha="center",
            va="top",
            fontsize=7,
            color="#333333",
            zorder=_Z["label"],
        )


def _margin(plan: FloorPlan) -> float:
    """Free band around the outline (metres) for exit labels, scale bar and north arrow."""
    xmin, ymin, xmax, ymax = plan.outline.bounds
    return max(4.0, 0.11 * max(xmax - xmin, ymax - ymin))


def _unit(plan: FloorPlan) -> float:
    """Size of marks in metres: about 1 m on a 60 m building, never below 0.6 m."""
    xmin, ymin, xmax, ymax = plan.outline.bounds
    return max(0.6, (max(xmax - xmin, ymax - ymin) + 2 * _margin(plan)) / 75.0)


def _fit_texts(
    ax: Axes, texts: Iterable[Text], extent: tuple[float, float, float, float], *, pad: float
) -> tuple[float, float, float, float]:
    """Widen the view so no label is cut off at the edge (needs a canvas that can measure text).

    Labels are sized in points, the view in metres: widening the view shrinks the metres per
    point (the equal-aspect box adjusts), so a label that fitted may stick out again. Measured
    again after each widening, until every label lies inside the axes (a few rounds).
    """
    texts = list(texts)
    try:
        renderer = ax.figure.canvas.get_renderer()
    except AttributeError:
        return extent
    if not texts or renderer is None:
        return extent
    x0, x1, y0, y1 = extent
    for _ in range(8):
        ax.apply_aspect()  # the box the equal aspect gives these limits, so transData is final
        inv = ax.transData.inverted()
        nx0, nx1, ny0, ny1 = x0, x1, y0, y1
        for t in texts:
            (ax0, ay0), (ax1, ay1) = inv.transform(t.get_window_extent(renderer).get_points())
            nx0, nx1, ny0, ny1 = min(nx0, ax0 - pad), max(nx1, ax1 + pad), min(ny0, ay0 - pad), max(ny1, ay1 + pad)
        if (nx0, nx1, ny0, ny1) == (x0, x1, y0, y1):
            break
        x0, x1, y0, y1 = nx0, nx1, ny0, ny1
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
    return (x0, x1, y0, y1)


def figure_size(plan: FloorPlan) -> tuple[float, float]:
    """Figure size in inches for :func:`render_plan`: the framed plan at its aspect, plus a legend column."""
    xmin, ymin, xmax, ymax = plan.outline.bounds
    m = 2 * _margin(plan)
    dx, dy = xmax - xmin + m, ymax - ymin + m
    plot_h = 7.5
    plot_w = min(max(plot_h * dx / dy, 4.5), 14.0)
    if plot_w == 14.0:  # very long plans: keep the aspect by lowering the plot instead
        plot_h = max(3.5, 14.0 * dy / dx)
    return (round(plot_w + 3.3, 2), round(plot_h + 0.95, 2))


def _add_geom(ax: Axes, geom: BaseGeometry, **style: Any) -> PathPatch | None:
    """Add a (multi)polygon, holes included, as one patch."""
    path = _geom_path(geom)
    if path is None:
        return None
    return _place(ax, PathPatch(path, **style))


def add_geom(ax: Axes, geom: BaseGeometry, **style: Any) -> PathPatch | None:
    """A (multi)polygon on a plan view's axes as one patch, holes included, without moving its
    limits (overlays such as a design's changes); ``style``: matplotlib patch keywords."""
    return _add_geom(ax, geom, **style)


def _place(ax: Axes, patch):
    """Add ``patch`` to ``ax`` without growing its data limits.

    ``add_patch`` measures every patch's Bezier extents for autoscaling (a tenth of a report's
    figure time, for the 170 patches of three plan views); the plan view sets its limits itself.
    """
    ax.add_artist(patch)
    return patch


def _geom_path(geom: BaseGeometry) -> MplPath | None:
    polys = [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon" and not g.is_empty]
    if not polys:
        return None
    verts, codes = [], []
    for poly in polys:
        for ring in (poly.exterior, *poly.interiors):
            coords = shapely.get_coordinates(ring)
            c = np.full(len(coords), MplPath.LINETO, np.uint8)
            c[0], c[-1] = MplPath.MOVETO, MplPath.CLOSEPOLY
            verts.append(coords)
            codes.append(c)
    return MplPath(np.concatenate(verts), np.concatenate(codes))


def _axes_of(
    guide: BaseGeometry, at: tuple[float, float], width: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Unit vectors along (u) and across (v) the wall at an opening, from the cut rectangle."""
    r = list(opening_rectangle(guide, at, width, 1.0).exterior.coords)
    (x0, y0), (x1, y1) = r[0], r[1]
    u = ((x1 - x0) / width, (y1 - y0) / width)
    return u, (-u[1], u[0])


def _draw_doors(ax: Axes, plan: FloorPlan) -> None:
    """Door leaves and quarter-circle swings, opening into the deeper side (the room, not the corridor).

    Openings of 1.5 m or more are drawn as double doors.
    """
    if not plan.doors or not plan.walls:
        return
    guide = shapely.union_all([LineString(w.path) if w.path is not None else w.area.exterior for w in plan.walls])
    walls = shapely.union_all([plan.interior_walls, plan.exterior_walls])
    shapely.prepare(walls)
    swings, door_leaves = [], []
    for d in plan.doors:
        u, v = _axes_of(guide, d.at, d.width)
        side = 1.0 if _depth(walls, d.at, u, v, d.width) >= _depth(walls, d.at, u, (-v[0], -v[1]), d.width) else -1.0
        leaf_dir = (side * v[0], side * v[1])
        half = d.width / 2
        if d.width >= 1.5:
            leaves = [
                ((d.at[0] - u[0] * half, d.at[1] - u[1] * half), u, half),
                ((d.at[0] + u[0] * half, d.at[1] + u[1] * half), (-u[0], -u[1]), half),
            ]
        else:
            leaves = [((d.at[0] - u[0] * half, d.at[1] - u[1] * half), u, d.width)]
        for hinge, closed, r in leaves:
            a_closed = math.atan2(closed[1], closed[0])
            a_open = math.atan2(leaf_dir[1], leaf_dir[0])
            sweep = (a_open - a_closed + math.pi) % (2 * math.pi) - math.pi  # the quarter turn, either way
            swings.append(
                [
                    (
                        hinge[0] + r * math.cos(a_closed + sweep * k / _ARC_STEPS),
                        hinge[1] + r * math.sin(a_closed + sweep * k / _ARC_STEPS),
                    )
                    for k in range(_ARC_STEPS + 1)
                ]
            )
            door_leaves.append([hinge, (hinge[0] + leaf_dir[0] * r, hinge[1] + leaf_dir[1] * r)])
    # Two collections, not a patch and a line per leaf: a plan has dozens of doors, and each
    # artist costs the figure its own bookkeeping and draw call.
    ax.add_collection(LineCollection(swings, colors=_C["door"], linewidths=0.5, zorder=_Z["door"]), autolim=False)
    ax.add_collection(LineCollection(door_leaves, colors=_C["door"], linewidths=0.9, zorder=_Z["door"]), autolim=False)


_ARC_STEPS = 12  # segments of a door's quarter-circle swing: smooth at report sizes


def _depth(
    walls: BaseGeometry,
    at: tuple[float, float],
    u: tuple[float, float],
    v: tuple[float, float],
    width: float,
    limit: float = 6.0,
) -> float:
    """How far the floor runs from a door along ``v``: three parallel rays, summed.

    The outer rays pass beside the door, so a door facing another door across a corridor still
    sees the corridor's far wall on that side.
    """
    total = 0.0
    for off in (-(width / 2 + 0.3), 0.0, width / 2 + 0.3):
        start = (at[0] + u[0] * off + v[0] * 0.2, at[1] + u[1] * off + v[1] * 0.2)
        ray = LineString([start, (start[0] + v[0] * limit, start[1] + v[1] * limit)])
        hit = ray.intersection(walls)
        total += limit if hit.is_empty else Point(start).distance(hit)
    return total


def _outward(plan: FloorPlan, e: Exit) -> tuple[tuple[float, float], tuple[float, float]]:
    """Along-wall and outward unit vectors at an exit."""
    u, v = _axes_of(plan.outline.boundary, e.at, e.width)
    probe = Point(e.at[0] + v[0] * 0.6, e.at[1] + v[1] * 0.6)
    if plan.outline.contains(probe):
        v = (-v[0], -v[1])
    return u, v


def _draw_exit_mark(ax: Axes, plan: FloorPlan, e: Exit, unit: float) -> None:
    u, n = _outward(plan, e)
    color = _C["entrance"] if e.is_entrance else _C["exit"]
    hw = e.width / 2
    ax.add_line(
        Line2D(
            [e.at[0] - u[0] * hw, e.at[0] + u[0] * hw],
            [e.at[1] - u[1] * hw, e.at[1] + u[1] * hw],
            color=color,
            linewidth=3.0,
            solid_capstyle="butt",
            zorder=_Z["exit"],
        )
    )
    _place(
        ax,
        FancyArrow(
            e.at[0] + n[0] * 0.4 * unit,
            e.at[1] + n[1] * 0.4 * unit,
            n[0] * 1.2 * unit,
            n[1] * 1.2 * unit,
            width=0.25 * unit,
            head_width=0.9 * unit,
            head_length=0.6 * unit,
            length_includes_head=True,
            color=color,
            linewidth=0,
            zorder=_Z["exit"],
        ),
    )


def _label_exits(ax: Axes, plan: FloorPlan, unit: float) -> dict[str, Text]:
    texts = {}
    for e in plan.exits:
        _, n = _outward(plan, e)
        x, y = e.at[0] + n[0] * 2.2 * unit, e.at[1] + n[1] * 2.2 * unit
        if abs(n[0]) >= abs(n[1]):
            ha, va = ("left" if n[0] > 0 else "right"), "center"
        else:
            ha, va = "center", ("bottom" if n[1] > 0 else "top")
        name = "main entrance" if e.is_entrance else e.id
        color = _C["entrance"] if e.is_entrance else _C["exit"]
        texts[e.id] = ax.text(
            x,
            y,
            f"{name}\n{e.width:g} m",
            ha=ha,
            va=va,
            fontsize=7.5,
            color=color,
            fontweight="bold",
            zorder=_Z["label"],
            linespacing=1.0,
            multialignment="center",
        )
    return texts


def _label_hiding(ax: Axes, plan: FloorPlan) -> dict[str, Text]:
    texts = {}
    bbox = {
        "boxstyle": "round,pad=0.2",
        "facecolor": "white",
        "edgecolor": _C["hiding"],
        "linewidth": 0.5,
        "alpha": 0.9,
    }
    for h in plan.hiding_places:
        c = h.area.representative_point() if not h.area.contains(h.area.centroid) else h.area.centroid
        cap = "open" if h.capacity is None else f"cap {h.capacity}"
        texts[h.id] = ax.text(
            c.x,
            c.y,
            f"{h.id}\n{cap}",
            ha="center",
            va="center",
            fontsize=7,
            color=_C["hiding"],
            zorder=_Z["label"],
            bbox=bbox,
            linespacing=1.0,
        )
    return texts


def _nice_length(span: float) -> float:
    target = span / 5.0
    for step in (1, 2, 5, 10, 20, 25, 50, 100, 200, 500, 1000):
        if step >= target:
            return float(step)
    return float(10 ** math.ceil(math.log10(target)))


def _draw_decorations(
    ax: Axes, plan: FloorPlan, extent: tuple[float, float, float, float], unit: float, texts: list[Text]
) -> None:
    """Scale bar and north arrow, each in a corner of the view clear of the building and labels."""
    x0, x1, y0, y1 = extent
    length = _nice_length(plan.outline.bounds[2] - plan.outline.bounds[0])
    pad = 0.4 * unit
    bar_w, bar_h = length, 1.6 * unit
    arrow_w, arrow_h = 1.6 * unit, 4.2 * unit
    corners = {
        "bl": lambda w, h: shapely.box(x0 + pad, y0 + pad, x0 + pad + w, y0 + pad + h),
        "br": lambda w, h: shapely.box(x1 - pad - w, y0 + pad, x1 - pad, y0 + pad + h),
        "tl": lambda w, h: shapely.box(x0 + pad, y1 - pad - h, x0 + pad + w, y1 - pad),
        "tr": lambda w, h: shapely.box(x1 - pad - w, y1 - pad - h, x1 - pad, y1 - pad),
    }
    taken = [plan.outline.buffer(0.5 * unit)] + _text_boxes(ax, texts)
    if len(taken) == 1:  # no measured labels: keep clear of where exit labels go
        taken += [Point(e.at).buffer(5.0 * unit) for e in plan.exits]

    def place(w: float, h: float, order: tuple[str, ...]) -> BaseGeometry:
        boxes = [corners[k](w, h) for k in order]
        free = [b for b in boxes if not any(b.intersects(t) for t in taken)]
        best = free[0] if free else min(boxes, key=lambda b: sum(b.intersection(t).area for t in taken))
        taken.append(best)
        return best

    bx, by, _, _ = place(bar_w, bar_h, ("bl", "br", "tl", "tr")).bounds
    seg = length / 2
    for i in range(2):
        _place(
            ax,
            Rectangle(
                (bx + i * seg, by),
                seg,
                0.35 * unit,
                facecolor="black" if i == 0 else "white",
                edgecolor="black",
                linewidth=0.6,
                zorder=_Z["label"],
            ),
        )
    for frac, txt in ((0.0, "0"), (0.5, f"{seg:g}"), (1.0, f"{length:g} m")):
        ax.text(bx + frac * length, by + 0.55 * unit, txt, ha="center", va="bottom", fontsize=7, zorder=_Z["label"])

    ax0, ay0, ax1, ay1 = place(arrow_w, arrow_h, ("tl", "tr", "br", "bl")).bounds
    cx, shaft = (ax0 + ax1) / 2, (ay1 - ay0) * 0.7
    _place(
        ax,
        FancyArrow(
            cx,
            ay0,
            0,
            shaft,
            width=0.25 * unit,
            head_width=arrow_w * 0.8,
            head_length=shaft * 0.4,
            length_includes_head=True,
            color="black",
            zorder=_Z["label"],
        ),
    )
    ax.text(
        cx, ay0 + shaft + 0.2 * unit, "N", ha="center", va="bottom", fontsize=9, fontweight="bold", zorder=_Z["label"]
    )


def _text_boxes(ax: Axes, texts: list[Text]) -> list[BaseGeometry]:
    """Labels' extents as data-space boxes; empty if the canvas cannot measure text."""
    try:
        renderer = ax.figure.canvas.get_renderer()
    except AttributeError:
        return []
    inv = ax.transData.inverted()
    boxes = []
    for t in texts:
        (a, b), (c, d) = inv.transform(t.get_window_extent(renderer).get_points())
        boxes.append(shapely.box(min(a, c), min(b, d), max(a, c), max(b, d)))
    return boxes


def _element_style(o: Any) -> tuple[dict[str, Any], str]:
    """Patch style and legend label of a design element's obstacle."""
    if o.kind in _ELEMENT_STYLE:
        style, label = _ELEMENT_STYLE[o.kind]
        return dict(style), label
    name = o.kind.replace("_", " ")
    if not o.blocks_occupants:
        return (
            {"facecolor": "none", "edgecolor": _C["shooter_only"], "linewidth": 1.0, "hatch": "...."},
            f"{name} (blocks the shooter only)",
        )
    face = _C["obstacle_solid"] if o.blocks_sight else _C["obstacle_clear"]
    return (
        {"facecolor": face, "edgecolor": "#1b6f8a", "linewidth": 0.8},
        f"{name} ({'blocks sight' if o.blocks_sight else 'see-through'})",
    )


def _legend_handles(plan: FloorPlan) -> list[Any]:
    handles: list[Any] = [
        Patch(facecolor=_C["exterior"], edgecolor=_C["exterior"], label="exterior wall"),
        Patch(facecolor=_C["interior"], edgecolor=_C["interior"], label="interior wall"),
        Line2D([], [], color=_C["door"], linewidth=0.9, label="door (leaf and swing)"),
        Line2D([], [], color=_C["exit"], linewidth=3.0, label="exit"),
        Line2D([], [], color=_C["entrance"], linewidth=3.0, label="main entrance"),
    ]
    if plan.hiding_places:
        handles.append(
            Patch(facecolor=_C["hiding_fill"], edgecolor=_C["hiding"], hatch="///", label="hiding place (capacity)")
        )
    plain = [o for o in plan.obstacles if o.kind in _PLAIN_KINDS]
    stops_people = [o for o in plain if o.blocks_occupants]
    if any(o.blocks_sight for o in stops_people):
        handles.append(Patch(facecolor=_C["obstacle_solid"], edgecolor="#444444", label="obstacle, blocks sight"))
    if any(not o.blocks_sight for o in stops_people):
        handles.append(Patch(facecolor=_C["obstacle_clear"], edgecolor="#444444", label="obstacle, see-through"))
    if len(stops_people) < len(plain):
        handles.append(
            Patch(facecolor="none", edgecolor=_C["shooter_only"], linestyle=":", label="blocks the shooter only")
        )
    if plan.shooter_spawn is not None:
        handles.append(
            Patch(
                facecolor=_SPAWN_FILL,
                edgecolor=_C["spawn"],
                linestyle="--",
                label="shooter spawn (4 x 4 m)" if tuple(plan.shooter_spawn.size) == (4.0, 4.0) else "shooter spawn",
            )
        )
    seen: dict[str, int] = {}  # elements per kind (posts for bollards: one row is many)
    for o in plan.obstacles:
        if o.kind not in _PLAIN_KINDS:
            seen[o.kind] = seen.get(o.kind, 0) + (len(getattr(o.area, "geoms", [o.area])) if o.kind == "bollard" else 1)
    for kind, count in seen.items():
        style, label = _element_style(next(o for o in plan.obstacles if o.kind == kind))
        handles.append(Patch(**style, label=label if kind == "lock" else f"{label} \u00d7 {count}"))
    return handles
