"""The sidecar YAML an IFC model (or a USD stage from another tool) may come with: what it cannot say.

IFC has no notion of hiding places or of how many people are in a building, and real models
rarely mark their main entrance. A small YAML file beside the model supplies those::

    storey: Erdgeschoss              # optional, like --storey
    entrance: Haustuer               # optional, like --entrance (door id, Name, Tag or GlobalId)
    occupants: 12                    # or {count: 12}
    hiding_places:
      - {space: Schlafzimmer, capacity: 4, protected: true}   # an IfcSpace's footprint
      - {usage: office}                                        # every space used as an office
      - {id: closet, area: [[1, 1], [2, 1], [2, 2], [1, 2]]}   # or an explicit area (metres)
    exits:                           # extra exits the model lacks (model coordinates, metres)
      - {id: fire-door, at: [12, 5], width: 1.0}
      - {id: bridge, at: [20, 3], width: 1.2, storey: Level 2}   # on an upper storey
    shooter_spawn: {center: [2, 5], size: [2, 2]}

Coordinates are the model's world coordinates in metres (what ``asi-design render`` draws).
When the whole building is read (no ``storey:``), an exit or a hiding place ``area`` goes on the
ground floor unless it names its ``storey`` (Name or GlobalId, as ``--storey`` takes): doors to
the outside on other storeys are balconies, not exits, until the sidecar says so. A ``space`` or
``usage`` is looked for on every storey; ``occupants`` is the whole building's, shared among the
storeys by floor area; the spawn is on the ground floor.
A USD stage takes ``entrance``, ``occupants``, ``hiding_places`` and ``shooter_spawn``.

The file is checked with the rules plans and batch files share (:mod:`asi_design.io.schema`: an
unknown key is an error with a "did you mean"; names of things in the model, ``storey``,
``entrance``, ``space`` and ids, may be whole numbers, ``space: 101``), through the same point,
width and spawn types as a plan's (:mod:`._plan_model`), so a mistake reads the same in both.
"""

# No "from __future__ import annotations": msgspec reads the models' annotations at run time, and as
# objects they cost nothing to resolve (as strings, about 10 ms on the first file read).

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from asi_design.io._plan_model import ClearWidth, ExitAt, ExitId, Ring, SpawnIn, corners
from asi_design.io._yaml_safe import load_sidecar_data
from asi_design.io.schema import Flag, Id, Invalid, Model, Text, about, validate, within

__all__ = ["Sidecar", "SidecarExit", "SidecarHiding", "read_sidecar"]

Count = Annotated[int, within("a whole number >= 1", ge=1)]
Name = Annotated[Id, about("a name (a string or a whole number)")]


@dataclass(frozen=True, kw_only=True)
class SidecarHiding:
    """A hiding place named by a room (``space``), every room of a ``usage``, or an explicit ``area`` ring."""

    where: str
    id: str | None = None
    space: str | None = None
    usage: str | None = None
    area: tuple[tuple[float, float], ...] | None = None
    capacity: int | None = None
    protected: bool = False
    storey: str | None = None


@dataclass(frozen=True, kw_only=True)
class SidecarExit:
    where: str
    id: str
    at: tuple[float, float]
    width: float
    storey: str | None = None


@dataclass(frozen=True, kw_only=True)
class Sidecar:
    """A parsed sidecar; ``path`` is kept so later errors can name it."""

    path: str
    storey: str | None = None
    entrance: str | None = None
    occupants: int | None = None
    hiding_places: tuple[SidecarHiding, ...] = ()
    exits: tuple[SidecarExit, ...] = ()
    spawn: tuple[tuple[float, float], tuple[float, float]] | None = None


# ---------------------------------------------------------------------- the file's models
class _HidingIn(Model, frozen=True, kw_only=True):
    WHAT = "a hiding place {space: ...}, {usage: ...} or {id: ..., area: [[x, y], ...]}"
    id: Id | None = None
    space: Name | None = None
    usage: Text | None = None
    area: Ring | None = None
    capacity: Count | None = None
    protected: Flag | None = None
    storey: Name | None = None

    def check(self) -> None:
        if sum(x is not None for x in (self.space, self.usage, self.area)) != 1:
            raise Invalid(
                "",
                "give exactly one of space (a room's name), usage (a word its use contains) or area (a ring of points)",
            )


class _ExitIn(Model, frozen=True, kw_only=True):
    WHAT = "an exit {id: ..., at: [x, y], width: w}"
    id: ExitId
    at: ExitAt
    width: ClearWidth
    storey: Name | None = None


class _OccupantsIn(Model, frozen=True, kw_only=True):
    WHAT = "a mapping {count: n}"
    count: Count | None = None


class _SidecarIn(Model, frozen=True, kw_only=True):
    WHAT = "a mapping (storey, entrance, occupants, hiding_places, exits, shooter_spawn)"
    storey: Name | None = None
    entrance: Annotated[Id | None, about("a door's id, Name, Tag or GlobalId (a string or a whole number)")] = None
    occupants: Annotated[Count | _OccupantsIn | None, about("a whole number >= 1 or {count: n}")] = None
    hiding_places: Annotated[tuple[_HidingIn, ...] | None, about("a list of hiding places")] = None
    exits: Annotated[tuple[_ExitIn, ...] | None, about("a list of exits")] = None
    shooter_spawn: SpawnIn | None = None


def read_sidecar(path: str | Path) -> Sidecar:
    """Parse a sidecar file (the guarded loader plans get); every error names the file and key path.

    The same rules as plans and batch files (:mod:`asi_design.io.schema`); lengths are metres.
    """
    p = Path(path)
    car = validate(load_sidecar_data(p), _SidecarIn, path=str(p))  # the guards plans get
    occupants = car.occupants.count if isinstance(car.occupants, _OccupantsIn) else car.occupants
    spawn = None
    if car.shooter_spawn is not None:
        size: Any = car.shooter_spawn.size
        side = (4.0, 4.0) if size is None else (size[0], size[1]) if isinstance(size, tuple) else (size, size)
        spawn = (_xy(car.shooter_spawn.center), side)
    return Sidecar(
        path=str(p),
        storey=_str(car.storey),
        entrance=_str(car.entrance),
        occupants=occupants,
        hiding_places=tuple(
            SidecarHiding(
                where=f"hiding_places[{i}]",
                id=_str(h.id),
                space=_str(h.space),
                usage=h.usage,
                area=None
                if h.area is None
                else tuple(corners([_xy(q) for q in h.area], f"hiding_places[{i}].area", path=str(p))),
                capacity=h.capacity,
                protected=bool(h.protected),
                storey=_str(h.storey),
            )
            for i, h in enumerate(car.hiding_places or ())
        ),
        exits=tuple(
            SidecarExit(where=f"exits[{i}]", id=str(e.id), at=_xy(e.at), width=e.width, storey=_str(e.storey))
            for i, e in enumerate(car.exits or ())
        ),
        spawn=spawn,
    )


def _xy(p: tuple[float, ...]) -> tuple[float, float]:
    return (p[0], p[1])


def _str(v: str | int | None) -> str | None:
    return None if v is None else str(v)
