"""One colour language: every state and object asi-design draws has one colour, everywhere.

The matplotlib figures (:mod:`~asi_design.drawing.plan_view`, :mod:`~asi_design.drawing.figures`,
:mod:`~asi_design.drawing.comparison`) and the replay's SVG (``replay.js``, which reads the
scene's ``palette``, :func:`~asi_design.drawing.replay.plan_scene`) take their colours from
:data:`COLOURS`, so "harmed" is one wine red in a histogram, on a heat map's marker and on an
occupant's dot in the replay, and a hiding place is the yellow of a sheltered occupant.

The hues are Okabe & Ito's colour-blind safe set (and Paul Tol's wine and cyan where that set
runs out), chosen so that no two things a reader must tell apart differ by hue alone: the shooter
(vermillion) and the harmed (wine) differ in lightness too; an exit (bluish green) and the main
entrance (the same green, much darker); a blocked exit is grey, crossed.

:data:`ACCENT` is reserved for *what a design changes* (design elements a variant adds, exits it
adds or blocks, doors it widens; :mod:`~asi_design.drawing.changes`): no state or object below
uses it or a near blue, so the change is found at a glance.

>>> COLOURS["harmed"] == COLOURS["harm_marker"]
True
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["ACCENT", "ACCENT_LABEL", "COLOURS", "HARM_CMAP", "VARIANT_COLOURS", "colour"]

ACCENT = "#0050d0"
ACCENT_LABEL = "the design's change"

_C = {
    # the plan
    "floor": "#f4f1ea",
    "wall": "#1f1f1f",
    "interior_wall": "#8a8a8a",
    "door": "#6d6d6d",
    "exit": "#009e73",
    "entrance": "#00573f",
    "blocked_exit": "#5c5c5c",
    "hiding": "#c99a00",
    "hiding_fill": "#f6eab4",
    "obstacle": "#d9c9a8",
    "obstacle_solid": "#5a5a5a",
    "room_label": "#333333",
    # the attacker and what it does
    "shooter": "#d55e00",
    "harmed": "#882255",
    # occupants' states (the replay's, the outcomes' of the figures)
    "waiting": "#9a9a9a",
    "walking": "#88ccee",
    "in_building": "#88ccee",
    "sheltered": "#c99a00",
    "evacuated": "#009e73",
    # what is neither
    "neutral": "#4d4d4d",
}
_C["harm_marker"] = _C["harmed"]
_C["spawn"] = _C["shooter"]

#: Every named colour, read-only: plan objects, the shooter, harms and occupants' states.
COLOURS = MappingProxyType(_C)

#: The heat map of harm: white to the harmed colour's wine, through pinks (matplotlib's ``RdPu``).
HARM_CMAP = "RdPu"

#: Variants in a comparison's lines and bars, in order: neutral first (the baseline), then
#: Okabe & Ito's hues that are neither the accent nor a state above.
VARIANT_COLOURS = ("#4d4d4d", "#e69f00", "#cc79a7", "#117733", "#999933", "#661100", "#6699cc", "#f0e442", "#aa4499")


def colour(name: str) -> str:
    """The colour of a state or object by name; an unknown name is a bug, so it raises.

    >>> colour("evacuated")
    '#009e73'
    """
    try:
        return _C[name]
    except KeyError:
        raise KeyError(f"no colour named {name!r} in the palette") from None
