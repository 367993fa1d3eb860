"""IFC model queries for the IFC reader: opening a file safely, storeys, and what is on one.

Everything here is semantics (relationships and property sets), no geometry; :mod:`._ifc_geometry`
turns the elements it picks into sections. Kept apart so each half can be read on its own.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import ifcopenshell
import ifcopenshell.util.element as ifc_element
import ifcopenshell.util.placement as ifc_placement
import ifcopenshell.util.unit as ifc_unit

from asi_design.core.errors import GeometryError, PlanError, PlanFormatError
from asi_design.core.registry import suggest

__all__ = [
    "Storey",
    "boundary_externals",
    "boundary_spaces",
    "external_flag",
    "fire_exit_flag",
    "host_walls",
    "open_model",
    "select_storey",
    "space_label",
    "storey_elements",
    "storeys",
]

_WALL_TYPES = ("IfcWall", "IfcCurtainWall")  # IfcWall covers IfcWallStandardCase and IfcWallElementedCase
_PSET_OF = {"IfcWall": "Pset_WallCommon", "IfcCurtainWall": "Pset_CurtainWallCommon", "IfcDoor": "Pset_DoorCommon"}
_HEAD = b"ISO-10303-21;"
_TAIL = b"END-ISO-10303-21;"


@dataclass(frozen=True)
class Storey:
    """One IfcBuildingStorey: ``elevation`` in metres (``None`` when the file gives none)."""

    entity: ifcopenshell.entity_instance
    name: str
    global_id: str
    elevation: float | None
    placement_z: float

    @property
    def label(self) -> str:
        return self.name or self.global_id

    @property
    def floor_z(self) -> float:
        """Where the storey's floor is, for the cut: Elevation, else its placement, else 0."""
        return self.elevation if self.elevation is not None else self.placement_z

    def describe(self) -> str:
        elev = "no elevation" if self.elevation is None else f"{self.elevation:g} m"
        return f"{self.name or '(unnamed)'} [{self.global_id}, {elev}]"


def open_model(path: Path) -> ifcopenshell.file:
    """Open ``path`` as STEP IFC; a :class:`PlanFormatError` if it is not one or is cut short.

    ifcopenshell parses a truncated file without complaint (it just stops), so the STEP head and
    ``END-ISO-10303-21;`` trailer are checked first: a half-copied model must not import silently.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(64).lstrip(b"\xef\xbb\xbf \t\r\n")
            fh.seek(0, 2)
            size = fh.tell()
            fh.seek(max(0, size - 512))
            tail = fh.read().rstrip()
    except OSError as exc:
        raise PlanFormatError(f"cannot read file: {exc.strerror or exc}", path=str(path)) from exc
    if not head.startswith(_HEAD):
        raise PlanFormatError("not an IFC file (no 'ISO-10303-21;' STEP header)", path=str(path))
    if not tail.endswith(_TAIL):
        raise PlanFormatError("truncated IFC file (no 'END-ISO-10303-21;' at the end)", path=str(path))
    problem = header_problem(path)
    if problem is not None:  # ifcopenshell's header parser crashes the process on some of these
        raise PlanFormatError(f"not a readable IFC file: {problem}", path=str(path))
    try:
        model = ifcopenshell.open(str(path))
    except Exception as exc:  # ifcopenshell raises plain RuntimeError/IOError with parser text
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise PlanFormatError(f"not a readable IFC file: {msg}", path=str(path)) from exc
    if not model.by_type("IfcProject"):
        raise PlanFormatError("IFC file has no IfcProject (is it a model at all?)", path=str(path))
    return model


_HEADER_READ = 1 << 16  # bytes; a STEP header is a few hundred
_VALUE = re.compile(
    rb"""\s*(?:'(?:[^']|'')*'|\$|\*|[+-]?\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|\.[A-Z_][A-Z0-9_]*\.|\#\d+|"""
    rb"""(?P<typed>[A-Z_][A-Z0-9_]*)(?=\s*\())""",
    re.S | re.I,
)
_ENTRY = re.compile(rb"\s*([A-Z_][A-Z0-9_]*)\s*(?=\()", re.I)
_HEADER_ENTRIES = (b"FILE_DESCRIPTION", b"FILE_NAME", b"FILE_SCHEMA")


def _parameters(b: bytes, i: int) -> int:
    """Index after the parenthesised STEP parameter list starting at ``b[i] == '('``; ValueError if malformed."""
    i += 1
    first = True
    while True:
        while i < len(b) and b[i] in b" \t\r\n":
            i += 1
        if i >= len(b):
            raise ValueError("unclosed parenthesis")
        if b[i : i + 1] == b")" and first:
            return i + 1
        if b[i : i + 1] == b"(":
            i = _parameters(b, i)
        else:
            m = _VALUE.match(b, i)
            if m is None or m.end() == i:
                raise ValueError(f"unexpected {b[i : i + 12]!r}")
            i = m.end()
            if m.group("typed"):
                i = _parameters(b, b.index(b"(", i))
        while i < len(b) and b[i] in b" \t\r\n":
            i += 1
        if b[i : i + 1] == b",":
            i, first = i + 1, False
            continue
        if b[i : i + 1] == b")":
            return i + 1
        raise ValueError(f"unexpected {b[i : i + 12]!r}")


def header_problem(path: Path) -> str | None:
    """What is wrong with the STEP HEADER section of ``path``, or None when it is well formed.

    ifcopenshell (0.8) dies with a segmentation fault, taking the whole command with it, on some
    malformed headers (an unquoted word in FILE_SCHEMA), so they are checked here first: the
    three entries FILE_DESCRIPTION, FILE_NAME and FILE_SCHEMA, each a well-formed parameter list.
    """
    with open(path, "rb") as fh:
        head = fh.read(_HEADER_READ)
    start, end = head.find(b"HEADER;"), head.find(b"ENDSEC;")
    if start < 0 or end < start:
        return "no HEADER; ... ENDSEC; section at the start of the STEP file"
    body, i, seen = head[start + len(b"HEADER;") : end], 0, []
    try:
        while body[i:].strip():
            m = _ENTRY.match(body, i)
            if m is None:
                raise ValueError(f"unexpected {body[i : i + 12].strip()!r}")
            i = _parameters(body, m.end())
            while i < len(body) and body[i] in b" \t\r\n":
                i += 1
            if body[i : i + 1] != b";":
                raise ValueError(f"no ';' after {m.group(1).decode(errors='replace')}")
            seen.append(m.group(1).upper())
            i += 1
    except (ValueError, IndexError) as exc:
        return f"malformed STEP header ({exc})"
    missing = [n.decode() for n in _HEADER_ENTRIES if n not in seen]
    return f"STEP header lacks {', '.join(missing)}" if missing else None


def unit_scale(model: ifcopenshell.file) -> float:
    """Metres per file length unit (0.001 for a millimetre model)."""
    try:
        return float(ifc_unit.calculate_unit_scale(model))
    except Exception:  # a model without IfcUnitAssignment is metres by the schema's default
        return 1.0


def storeys(model: ifcopenshell.file) -> list[Storey]:
    """All storeys, lowest first (a storey without Elevation sorts as 0 m)."""
    scale = unit_scale(model)
    out = []
    for s in model.by_type("IfcBuildingStorey"):
        elev = None if s.Elevation is None else float(s.Elevation) * scale
        try:
            z = float(ifc_placement.get_local_placement(s.ObjectPlacement)[2, 3]) * scale if s.ObjectPlacement else 0.0
        except Exception:
            z = 0.0
        out.append(Storey(s, (s.Name or "").strip(), s.GlobalId, elev, z))
    out.sort(key=lambda st: (st.elevation if st.elevation is not None else 0.0, st.global_id))
    return out


def select_storey(all_storeys: list[Storey], wanted: str | None, has_walls, path: Path) -> Storey:
    """The storey named (Name, case-insensitive, or GlobalId) or, by default, the ground floor.

    Ground floor: among storeys with walls, the elevation closest to 0, preferring >= 0 (so a
    foundation level at -1.25 m loses to Level 1 at 0 m).
    """
    listing = ", ".join(s.describe() for s in all_storeys) or "none"
    if not all_storeys:
        raise GeometryError("IFC model has no IfcBuildingStorey", path=str(path))
    if wanted is not None:
        key = str(wanted).strip()
        for s in all_storeys:
            if s.global_id == key or (s.name and s.name.casefold() == key.casefold()):
                return s
        names = [s.name for s in all_storeys if s.name] + [s.global_id for s in all_storeys]
        raise PlanError(f"no storey {key!r}{suggest(key, names)}; storeys: {listing}", path=str(path))
    walled = [s for s in all_storeys if has_walls(s)]
    if not walled:
        raise GeometryError(f"no storey has walls; storeys: {listing}", path=str(path))

    def rank(s: Storey) -> tuple[int, float]:
        e = s.elevation if s.elevation is not None else 0.0
        return (0 if e >= -1e-6 else 1, abs(e))

    return min(walled, key=rank)


def storey_elements(storey: Storey, ifc_class: str | tuple[str, ...]) -> list:
    """Elements of ``ifc_class`` on ``storey``: contained, or reached through decomposition."""
    classes = (ifc_class,) if isinstance(ifc_class, str) else ifc_class
    found = {}
    for el in ifc_element.get_decomposition(storey.entity):
        if any(el.is_a(c) for c in classes):
            found[el.id()] = el
    return [found[k] for k in sorted(found)]


def _is_a_any(el, classes: tuple[str, ...]) -> str | None:
    return next((c for c in classes if el.is_a(c)), None)


def external_flag(el) -> bool | None:
    """``IsExternal`` from the element's common property set (type psets inherited); None if unset."""
    cls = _is_a_any(el, tuple(_PSET_OF))
    if cls is None:
        return None
    value = ifc_element.get_pset(el, _PSET_OF[cls], "IsExternal")
    return value if isinstance(value, bool) else None


def fire_exit_flag(door) -> bool | None:
    """``Pset_DoorCommon.FireExit`` (type psets inherited); None if unset."""
    value = ifc_element.get_pset(door, "Pset_DoorCommon", "FireExit")
    return value if isinstance(value, bool) else None


def host_walls(door) -> list:
    """Walls a door sits in: IfcRelFillsElement -> opening -> IfcRelVoidsElement -> wall."""
    hosts = []
    for fills in getattr(door, "FillsVoids", None) or ():
        opening = fills.RelatingOpeningElement
        for voids in getattr(opening, "VoidsElements", None) or ():
            if voids.RelatingBuildingElement is not None:  # a broken file may leave it unset
                hosts.append(voids.RelatingBuildingElement)
    return hosts


def boundary_externals(model: ifcopenshell.file) -> tuple[set[int], set[int]]:
    """Ids of elements with an EXTERNAL space boundary, and of all elements with any boundary."""
    external, bounded = set(), set()
    for rel in model.by_type("IfcRelSpaceBoundary"):
        el = rel.RelatedBuildingElement
        if el is None:
            continue
        bounded.add(el.id())
        if str(rel.InternalOrExternalBoundary or "").upper().startswith("EXTERNAL"):
            external.add(el.id())
    return external, bounded


def boundary_spaces(model: ifcopenshell.file) -> dict[int, set[int]]:
    """Element id -> ids of the IfcSpaces it bounds (which rooms a door opens into)."""
    out: dict[int, set[int]] = {}
    for rel in model.by_type("IfcRelSpaceBoundary"):
        el, space = rel.RelatedBuildingElement, rel.RelatingSpace
        if el is not None and space is not None and space.is_a("IfcSpace"):
            out.setdefault(el.id(), set()).add(space.id())
    return out


def space_label(space) -> str:
    """``LongName`` when there is one (``Flur``), else ``Name`` (``A101``)."""
    return (space.LongName or space.Name or f"space-{space.id()}").strip()


def width_of(door, scale: float) -> float | None:
    """``OverallWidth`` in metres, when the file gives a positive one."""
    w = getattr(door, "OverallWidth", None)
    return float(w) * scale if w is not None and math.isfinite(float(w)) and float(w) > 0 else None
