"""Drawing a :class:`~asi_design.world.grid.Grid` and its :class:`~asi_design.world.grid.NavFields`.

What an engineer looks at to trust the simulation world: did every wall come out watertight,
is every door open, which exit does each part of the floor run to (catchment areas), and how
far is it (distance field). :func:`draw_grid` draws on any matplotlib axes, in world metres, so
it overlays :func:`asi_design.drawing.render.draw_plan`; :func:`grid_overlay` packages it as an overlay
for :func:`asi_design.drawing.render.render_plan`.
"""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from asi_design.core.errors import AsiDesignError
from asi_design.core.registry import suggest
from asi_design.world.grid import WALL_EXTERIOR, WALL_INTERIOR, Grid, NavFields
from asi_design.world.navigation import compute_fields

__all__ = ["FIELDS", "draw_grid", "grid_overlay"]

FIELDS = ("nearest", "distance", "layers")

_LAYER_COLOURS = {
    "floor": "#ffffff",
    "exterior": "#202020",
    "interior": "#7f7f7f",
    "obstacle": "#c8a060",
    "exit": "#1a9641",
    "hiding": "#b07cc6",
    "spawn": "#e8505b",
    "sealed": "#ff00ff",
}
_ZORDER = 2.5  # asi_design.drawing.render.OVERLAY_ZORDER: above the floor, below the drawn walls


def _layer_codes(grid: Grid, nav: NavFields | None) -> np.ndarray:
    code = np.zeros(grid.shape, dtype=np.int8)  # floor
    full = grid.blocks_occupants & grid.blocks_shooter & grid.blocks_sight
    partial = (grid.blocks_occupants | grid.blocks_shooter | grid.blocks_sight) & ~full
    if grid.lock_time is not None:
        partial |= np.isfinite(grid.lock_time)
    code[full & (grid.wall_kind == WALL_INTERIOR)] = 2
    code[partial] = 3
    code[grid.hiding_id >= 0] = 5
    code[grid.spawn] = 6
    if nav is not None:
        code[(nav.nearest < 0) & grid.walkable] = 7
    code[grid.wall_kind == WALL_EXTERIOR] = 1
    code[grid.exit_id >= 0] = 4
    return code


def draw_grid(
    ax: Axes,
    grid: Grid,
    nav: NavFields | None = None,
    *,
    field: str = "nearest",
    alpha: float = 0.55,
    contours: float | None = 5.0,
) -> list[Any]:
    """Draw one view of ``grid`` on ``ax`` and return legend handles for it.

    Args:
        field: ``"nearest"``: each walkable cell coloured by the goal it runs to, catchment
            boundaries drawn, distance contours on top; ``"distance"``: heat map of metres to
            the nearest goal; ``"layers"``: the raster layers themselves (walls, exits, hiding
            places, spawn, obstacles, sealed cells in magenta).
        contours: spacing in metres of the distance contour lines (``None``: none).
    """
    if field not in FIELDS:
        raise AsiDesignError(f"unknown grid view {field!r}{suggest(field, list(FIELDS))}")
    if field != "layers" and nav is None:
        nav = compute_fields(grid)
    ext = grid.extent
    handles: list[Any] = []
    img = dict(origin="lower", extent=ext, interpolation="nearest", zorder=_ZORDER)
    if field == "layers":
        names = list(_LAYER_COLOURS)
        # Above the drawn walls (below labels): this view is for checking the cells themselves.
        ax.imshow(
            _layer_codes(grid, nav),
            cmap=ListedColormap([_LAYER_COLOURS[n] for n in names]),
            vmin=-0.5,
            vmax=len(names) - 0.5,
            alpha=max(alpha, 0.85),
            **{**img, "zorder": 5.0},
        )
        handles += [Patch(facecolor=_LAYER_COLOURS[n], label=f"cells: {n}") for n in names[1:]]
        return handles

    walk = grid.walkable
    near_d = nav.nearest_dist
    if field == "distance":
        d = np.where(walk & np.isfinite(near_d), near_d, np.nan)
        im = ax.imshow(d, cmap="viridis_r", alpha=max(alpha, 0.8), **img)
        cax = ax.inset_axes((1.01, 0.0, 0.02, 0.35))
        cb = ax.figure.colorbar(im, cax=cax)
        cb.set_label("metres to nearest goal", fontsize=7)
        cb.ax.tick_params(labelsize=7)
    else:
        G = len(nav.goal_names)
        cmap = _goal_cmap(G)
        near = np.where(walk & (nav.nearest >= 0), nav.nearest, np.nan).astype(float)
        ax.imshow(near, cmap=cmap, vmin=-0.5, vmax=max(G, 1) - 0.5, alpha=alpha, **img)
        _catchment_edges(ax, grid, nav.nearest)
        counts = np.bincount(nav.nearest[walk & (nav.nearest >= 0)], minlength=G)
        for g, name in enumerate(nav.goal_names):
            area = counts[g] * grid.cell**2
            handles.append(Patch(facecolor=cmap(g), alpha=alpha, label=f"runs to {name} ({area:.0f} m\u00b2)"))
    if contours and np.isfinite(near_d[walk]).any():
        x = grid.origin[0] + (np.arange(grid.nx) + 0.5) * grid.cell
        y = grid.origin[1] + (np.arange(grid.ny) + 0.5) * grid.cell
        top = float(np.nanmax(np.where(walk & np.isfinite(near_d), near_d, np.nan)))
        levels = np.arange(contours, top + contours, contours)
        if len(levels):
            dm = np.ma.masked_invalid(np.where(walk, near_d, np.nan))
            cs = ax.contour(x, y, dm, levels=levels, colors="#303030", linewidths=0.4, alpha=0.6, zorder=_ZORDER + 0.05)
            ax.clabel(cs, fmt="%g m", fontsize=5, inline=True)
    return handles


def _goal_cmap(n: int) -> ListedColormap:
    base = matplotlib.colormaps["tab20"].colors
    return ListedColormap([base[(2 * i) % 20 if i < 10 else (2 * i + 1) % 20] for i in range(max(n, 1))])


def _catchment_edges(ax: Axes, grid: Grid, nearest: np.ndarray) -> None:
    """Draw cell edges between walkable cells whose nearest goals differ."""
    walk = grid.walkable & (nearest >= 0)
    x0, y0 = grid.origin
    c = grid.cell
    segs = []
    h = walk[:, :-1] & walk[:, 1:] & (nearest[:, :-1] != nearest[:, 1:])  # vertical edge at col j+1
    i, j = np.nonzero(h)
    xs = x0 + (j + 1) * c
    segs.append(np.stack([np.column_stack([xs, y0 + i * c]), np.column_stack([xs, y0 + (i + 1) * c])], axis=1))
    v = walk[:-1, :] & walk[1:, :] & (nearest[:-1, :] != nearest[1:, :])  # horizontal edge at row i+1
    i, j = np.nonzero(v)
    ys = y0 + (i + 1) * c
    segs.append(np.stack([np.column_stack([x0 + j * c, ys]), np.column_stack([x0 + (j + 1) * c, ys])], axis=1))
    ax.add_collection(LineCollection(np.concatenate(segs), colors="#101010", linewidths=0.8, zorder=_ZORDER + 0.1))


def grid_overlay(grid: Grid, nav: NavFields | None = None, *, field: str = "nearest"):
    """An ``overlay(ax, artists)`` for :func:`asi_design.drawing.render.render_plan`."""

    def overlay(ax: Axes, artists) -> None:
        handles = draw_grid(ax, grid, nav, field=field)
        artists.legend_handles.extend(handles)

    return overlay
