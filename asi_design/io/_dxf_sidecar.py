"""The DXF layer mapping and its sidecar YAML (``docs/formats.md``, "DXF").

A CAD drawing says what a line *is* only through its layer and, for doors, its block. The
defaults below are the AIA/NCS layer names most offices use (``A-WALL``, ``A-DOOR``, ...); a
sidecar YAML beside the drawing (``plan.dxf.yaml``, or ``--sidecar``) maps other names and says
what the drawing cannot::

    units: mm                          # when $INSUNITS is unset (or wrong): mm, cm, m, in, ft
    name: Lincoln Elementary, ground floor
    layers: {WAENDE: wall, TUEREN: door, NOTAUSGANG: exit, XREF-TITLE: ignore}
    blocks:                            # block name -> door kind, or {kind, width (metres)}
      TUER-90: door
      HAUPTEINGANG: entrance
      DOOR-GENERIC: {kind: door, width: 0.9}
    entrance: exit-3                   # the exit (by id) that is the main entrance
    wall_thickness: {exterior: 0.3, interior: 0.15}   # metres, or one number for both
    occupants: 120
    tolerance: 0.05                    # gap-healing tolerance in metres

A building (:mod:`._dxf_building`) adds ``storeys`` (each read from the layers with its
``prefix``, or from its own ``file``) and ``stairs`` (their links; the footprints are drawn)::

    storeys:
      - {id: ground, elevation: 0, prefix: "L0-", occupants: 20}
      - {id: first, name: First floor, elevation: 3.5, file: first.dxf}
    stairs:
      - {id: stair-1, storeys: [ground, first], width: 1.2}   # riser, tread, slope, landing, open

The file is checked like every input file (:mod:`asi_design.io.schema`: an unknown key or role
is an error with a "did you mean").
"""

# No "from __future__ import annotations": msgspec reads the models' annotations at run time.

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

from asi_design.core.registry import suggest
from asi_design.io._plan_model import ClearWidth, Length, StoreyId, Thickness, WallThicknessIn, check_stair_storeys
from asi_design.io._yaml_safe import load_sidecar_data
from asi_design.io.schema import Flag, Id, Invalid, Model, Text, about, choice, finite, validate, within

__all__ = [
    "BLOCK_KINDS",
    "DEFAULT_LAYERS",
    "DEFAULT_TOLERANCE",
    "ROLES",
    "UNIT_NAMES",
    "DxfSidecar",
    "DxfStairIn",
    "DxfStoreyIn",
    "read_dxf_sidecar",
    "sidecar_beside",
]

ROLES = (
    "outline",
    "wall",
    "door",
    "exit",
    "entrance",
    "hiding",
    "obstacle",
    "furniture",
    "spawn",
    "stair",
    "ignore",
)
"""What a layer can hold; ``furniture`` blocks walking but not sight, ``obstacle`` blocks both;
``stair`` holds stair footprints (closed polylines, a TEXT inside naming the stair)."""

BLOCK_KINDS = ("door", "exit", "entrance", "ignore")

DEFAULT_LAYERS: dict[str, str] = {
    **dict.fromkeys(("A-WALL-EXTR", "A-WALL-EXT", "A-AREA-GROS"), "outline"),
    **dict.fromkeys(("A-WALL", "A-WALL-INTR", "A-WALL-PRTN", "A-WALL-FULL", "WALL", "WALLS"), "wall"),
    **dict.fromkeys(("A-DOOR", "A-DOOR-INTR", "DOOR", "DOORS"), "door"),
    **dict.fromkeys(("A-DOOR-EXIT", "A-DOOR-EXTR", "A-EXIT", "EXIT", "EXITS"), "exit"),
    **dict.fromkeys(("A-DOOR-ENTR", "A-ENTR", "ENTRANCE"), "entrance"),
    **dict.fromkeys(("A-AREA-HIDE", "A-HIDE", "HIDING"), "hiding"),
    **dict.fromkeys(("A-FURN", "I-FURN", "A-EQPM"), "furniture"),
    **dict.fromkeys(("A-COLS", "S-COLS", "A-OBST", "OBSTACLE"), "obstacle"),
    **dict.fromkeys(("A-SPAWN", "SPAWN"), "spawn"),
    **dict.fromkeys(("A-FLOR-STRS", "A-STRS", "STAIRS"), "stair"),
}
"""Layer names (upper case: DXF layer names are case-insensitive) and the role each holds."""

UNIT_NAMES: dict[str, float] = {"mm": 0.001, "cm": 0.01, "m": 1.0, "in": 0.0254, "ft": 0.3048}
"""Metres per drawing unit, by the names a sidecar's ``units`` takes."""

DEFAULT_TOLERANCE = 0.05
"""Metres: wall ends closer than this are joined (docs/formats.md, "DXF", "Healing")."""

Role = Annotated[Literal[ROLES], choice("layer role")]  # type: ignore[valid-type]
Kind = Annotated[Literal[BLOCK_KINDS], choice("door kind")]  # type: ignore[valid-type]
UnitName = Annotated[Literal["mm", "cm", "m", "in", "ft"], choice("units")]


@dataclass(frozen=True, kw_only=True)
class DxfSidecar:
    """A parsed DXF sidecar (or the defaults, when there is none); lengths in metres.

    Attributes:
        layers: upper-cased layer name -> role, the defaults updated by the file's ``layers``.
        blocks: upper-cased block name -> ``(kind, width or None)``.
    """

    path: str | None = None
    units: str | None = None
    name: str | None = None
    layers: dict[str, str] = field(default_factory=lambda: dict(DEFAULT_LAYERS))
    blocks: dict[str, tuple[str, float | None]] = field(default_factory=dict)
    entrance: str | None = None
    exterior_thickness: float | None = None
    interior_thickness: float | None = None
    occupants: int | None = None
    tolerance: float = DEFAULT_TOLERANCE
    storeys: tuple["DxfStoreyIn", ...] = ()
    stairs: tuple["DxfStairIn", ...] = ()


Occupants = Annotated[int, within("a whole number of people >= 0", ge=0)]


class DxfStoreyIn(Model, frozen=True, kw_only=True):
    """A storey of a building drawing: its layers (``prefix``) and/or its drawing (``file``)."""

    WHAT = "a storey {id, elevation, prefix: L1- or file: first.dxf, name, occupants, units}"
    id: StoreyId
    elevation: Annotated[float, finite("an elevation in metres (a number)")]
    name: Text | None = None
    prefix: Annotated[str, about("a layer-name prefix (a string, e.g. L1-)")] | None = None
    file: Annotated[str, about("a DXF file's path, relative to the sidecar")] | None = None
    occupants: Occupants | None = None
    units: UnitName | None = None

    def check(self) -> None:
        if self.prefix is None and self.file is None:
            raise Invalid(
                "prefix", "missing: give prefix (the storey's layers, e.g. L1-) or file (its own drawing), or both"
            )
        if self.prefix is not None and not self.prefix.strip():
            raise Invalid("prefix", "an empty prefix; give the start of the storey's layer names, e.g. L1-")


class DxfStairIn(Model, frozen=True, kw_only=True):
    """A stair's links and sizes (metres); its footprint is drawn on a stair layer."""

    WHAT = "a stair {id, storeys: [a, b], width: w, riser, tread, slope, landing, open}"
    id: Annotated[Id, about(hint="the stair's id, also the TEXT inside its footprint")]
    storeys: Annotated[tuple[StoreyId, ...], about("a list of storey ids [a, b, ...]", hint="the storeys it joins")]
    width: ClearWidth
    riser: Annotated[float, finite("a positive step height in metres", gt=0)] | None = None
    tread: Annotated[float, finite("a positive step depth in metres", gt=0)] | None = None
    slope: Annotated[float, finite("a ramp's rise over run, above 0 and at most 1", gt=0, le=1)] | None = None
    landing: Length | None = None
    open: Flag | None = None

    def check(self) -> None:
        check_stair_storeys(self.storeys)


class _BlockIn(Model, frozen=True, kw_only=True):
    WHAT = "a block mapping {kind: door, width: w}"
    kind: Kind
    width: Annotated[float, finite("a positive width in metres", gt=0)] | None = None


class _SidecarIn(Model, frozen=True, kw_only=True):
    WHAT = "a mapping (units, name, layers, blocks, entrance, wall_thickness, occupants, tolerance, storeys, stairs)"
    units: UnitName | None = None
    name: Text | None = None
    layers: Annotated[dict[str, Role], about("a mapping of layer names to roles")] | None = None
    blocks: Annotated[dict[str, Kind | _BlockIn], about("a mapping of block names to door kinds")] | None = None
    entrance: Id | None = None
    wall_thickness: (
        Annotated[Thickness | WallThicknessIn, about("a positive thickness or {exterior, interior}")] | None
    ) = None
    occupants: Occupants | None = None
    tolerance: Annotated[float, finite("a tolerance in metres between 0 and 0.5", ge=0, le=0.5)] | None = None
    storeys: Annotated[tuple[DxfStoreyIn, ...], about("a list of storeys", min_length=1)] | None = None
    stairs: Annotated[tuple[DxfStairIn, ...], about("a list of stairs")] | None = None

    def check(self) -> None:
        if self.storeys is None:
            if self.stairs:
                raise Invalid("stairs", "stairs join storeys; list the storeys: (id, elevation, prefix or file)")
            return
        if self.occupants is not None:
            raise Invalid("occupants", "a building's occupants are given per storey: storeys[k].occupants")
        ids: dict[str, int] = {}
        for i, st in enumerate(self.storeys):
            if str(st.id) in ids:
                raise Invalid(f"storeys[{i}].id", f"storey id {st.id!r} is also storeys[{ids[str(st.id)]}]'s")
            ids[str(st.id)] = i
        seen: dict[str, int] = {}
        for j, sr in enumerate(self.stairs or ()):
            if str(sr.id) in seen:
                raise Invalid(f"stairs[{j}].id", f"stair id {sr.id!r} is also stairs[{seen[str(sr.id)]}]'s")
            seen[str(sr.id)] = j
            for k, sid in enumerate(sr.storeys):
                if str(sid) not in ids:
                    raise Invalid(f"stairs[{j}].storeys[{k}]", f"no storey {sid!r}{suggest(str(sid), list(ids))}")


def sidecar_beside(path: Path) -> Path | None:
    """``plan.dxf.yaml`` next to ``plan.dxf``, if there is one (never ``plan.yaml``: convert writes that)."""
    beside = path.with_name(path.name + ".yaml")
    return beside if beside.is_file() else None


def read_dxf_sidecar(path: str | Path | None) -> DxfSidecar:
    """The sidecar at ``path`` (the defaults for ``None``); every error names the file and key path."""
    if path is None:
        return DxfSidecar()
    p = Path(path)
    car = validate(load_sidecar_data(p), _SidecarIn, path=str(p))  # the guards plans get
    layers = dict(DEFAULT_LAYERS)
    layers.update({str(k).upper(): v for k, v in (car.layers or {}).items()})
    blocks = {
        str(k).upper(): (v, None) if isinstance(v, str) else (v.kind, v.width) for k, v in (car.blocks or {}).items()
    }
    t = car.wall_thickness
    ext, inner = (None, None) if t is None else (t, t) if isinstance(t, float) else (t.exterior, t.interior)
    return DxfSidecar(
        path=str(p),
        units=car.units,
        name=car.name,
        layers=layers,
        blocks=blocks,
        entrance=None if car.entrance is None else str(car.entrance),
        exterior_thickness=ext,
        interior_thickness=inner,
        occupants=car.occupants,
        tolerance=DEFAULT_TOLERANCE if car.tolerance is None else car.tolerance,
        storeys=car.storeys or (),
        stairs=car.stairs or (),
    )
