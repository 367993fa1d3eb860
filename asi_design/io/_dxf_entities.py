"""A DXF drawing's model space sorted by role: lines, door blocks, closed polylines, labels, in metres.

Only this module (and the writer) touch ezdxf objects; what it returns is plain tuples, so the
healing and assembling (:mod:`._dxf_heal`, :mod:`.dxf_plan`) are ordinary geometry. Every item
keeps its layer and entity handle, so an error can name them (``layer A-DOOR, INSERT #2F``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import ezdxf
from ezdxf import bbox as dxf_bbox

from asi_design.core.errors import AsiDesignError, PlanFormatError
from asi_design.io._dxf_sidecar import UNIT_NAMES, DxfSidecar

__all__ = [
    "INSUNITS",
    "Drawing",
    "Insert",
    "Line",
    "Shape",
    "Swing",
    "Text",
    "metres_per_unit",
    "open_document",
    "read_drawing",
]

INSUNITS: dict[int, str] = {1: "in", 2: "ft", 4: "mm", 5: "cm", 6: "m"}
"""The ``$INSUNITS`` codes read, by the unit each names (0 is "unitless")."""

Pt = tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class Line:
    """An open or closed polyline (a LINE is two points); ``width`` from an LWPOLYLINE's constant width."""

    points: tuple[Pt, ...]
    closed: bool
    layer: str
    handle: str
    width: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Insert:
    """A door block placed in the drawing: where its opening's centre is, its width, kind and id."""

    anchor: Pt
    width: float
    role: str  # door, exit or entrance (the layer's, or the block's from the sidecar)
    id: str | None
    block: str
    layer: str
    handle: str


@dataclass(frozen=True, kw_only=True)
class Swing:
    """A door swing drawn as an ARC: hinge, radius (the leaf's width) and the arc's two ends."""

    center: Pt
    radius: float
    ends: tuple[Pt, Pt]
    layer: str
    handle: str


@dataclass(frozen=True, kw_only=True)
class Text:
    at: Pt
    text: str
    layer: str
    handle: str


@dataclass(frozen=True, kw_only=True)
class Shape:
    """A closed polyline or a circle on an area layer (hiding place, obstacle, spawn)."""

    ring: tuple[Pt, ...]
    layer: str
    handle: str


@dataclass(kw_only=True)
class Drawing:
    """What :func:`read_drawing` found, by role; ``ignored`` counts entities per layer with no role."""

    lines: dict[str, list[Line]] = field(default_factory=dict)  # outline, wall, exit (LINE across an exit)
    inserts: list[Insert] = field(default_factory=list)
    swings: list[Swing] = field(default_factory=list)
    shapes: dict[str, list[Shape]] = field(default_factory=dict)
    texts: dict[str, list[Text]] = field(default_factory=dict)
    ignored: dict[str, int] = field(default_factory=dict)
    layers: tuple[str, ...] = ()
    custom: dict[str, str] = field(default_factory=dict)


def _guarded(read):
    """``read(doc, path, ...)`` with whatever ezdxf raises on a malformed entity or header (a
    mangled file parses, then an entity lacks what its type needs) as one line naming the file:
    the drawing is anyone's. Our own :class:`PlanFormatError` passes as it is."""

    @functools.wraps(read)
    def guarded(doc, path: Path, *args, **kwargs):
        try:
            return read(doc, path, *args, **kwargs)
        except AsiDesignError:
            raise
        except (ezdxf.DXFError, ValueError, TypeError, IndexError, KeyError, AttributeError) as exc:
            raise PlanFormatError(
                f"the drawing's data is malformed ({type(exc).__name__}: {_flat(exc)})", path=str(path)
            ) from exc  # --debug shows where: a bad file, or a bug of ours the guard would hide

    return guarded


@_guarded
def metres_per_unit(doc, path: Path, car: DxfSidecar) -> tuple[float, str]:
    """Metres per drawing unit and what said so: the sidecar's ``units``, else ``$INSUNITS``."""
    if car.units is not None:
        return UNIT_NAMES[car.units], f"units {car.units} (sidecar)"
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    unit = INSUNITS.get(code)
    if unit is None:
        what = "not set (0, unitless)" if code == 0 else f"{code}, a unit not read"
        raise PlanFormatError(
            f"$INSUNITS is {what}; expected 1 (in), 2 (ft), 4 (mm), 5 (cm) or 6 (m), "
            f"or units: in a sidecar {path.name}.yaml",
            path=str(path),
            where="$INSUNITS",
        )
    return UNIT_NAMES[unit], f"units {unit} ($INSUNITS {code})"


@_guarded
def read_drawing(doc, path: Path, car: DxfSidecar, scale: float, prefix: str | None = None) -> Drawing:
    """Sort model space by layer role, every length times ``scale`` (metres per drawing unit).

    With ``prefix`` (a storey's, ``L1-``) only the layers whose names start with it are read,
    each layer's role looked up by its name without the prefix (``L1-A-WALL`` is a wall).
    """
    pre = None if prefix is None else prefix.upper()
    names = sorted(layer.dxf.name for layer in doc.layers)
    out = Drawing(layers=tuple(n for n in names if pre is None or n.upper().startswith(pre)))
    out.custom = {str(k).upper(): str(v) for k, v in doc.header.custom_vars}
    for e in doc.modelspace():
        layer = str(e.dxf.get("layer", "0"))
        if pre is not None and not layer.upper().startswith(pre):
            continue  # another storey's, or nobody's
        role = car.layers.get(
            layer.upper() if pre is None else layer.upper()[len(pre) :], car.layers.get(layer.upper())
        )
        kind = e.dxftype()
        if kind == "INSERT":
            block_kind = car.blocks.get(str(e.dxf.name).upper())
            if block_kind is not None or role in ("door", "exit", "entrance") or "DOOR" in str(e.dxf.name).upper():
                ins = _insert(e, path, layer, role, block_kind, scale)
                if ins is not None:
                    _finite(path, layer, e, *ins.anchor, ins.width)
                    out.inserts.append(ins)
                continue
        if role is None or role == "ignore":
            out.ignored[layer] = out.ignored.get(layer, 0) + 1
            continue
        if kind in ("LINE", "LWPOLYLINE", "POLYLINE"):
            line = _line(e, layer, scale)
            if line is None:
                continue
            _finite(path, layer, e, *(v for pt in line.points for v in pt), line.width)
            if role in ("outline", "wall", "exit", "entrance"):
                out.lines.setdefault(role, []).append(line)
            elif line.closed:
                out.shapes.setdefault(role, []).append(Shape(ring=line.points, layer=layer, handle=line.handle))
            else:
                out.ignored[layer] = out.ignored.get(layer, 0) + 1
        elif kind == "CIRCLE" and role in ("hiding", "obstacle", "furniture", "spawn"):
            c, r = e.dxf.center, float(e.dxf.radius) * scale
            _finite(path, layer, e, c.x, c.y, r)
            ring = tuple(
                (c.x * scale + r * math.cos(2 * math.pi * k / 24), c.y * scale + r * math.sin(2 * math.pi * k / 24))
                for k in range(24)
            )
            out.shapes.setdefault(role, []).append(Shape(ring=ring, layer=layer, handle=e.dxf.handle))
        elif kind == "ARC" and role == "door":
            c, r = e.dxf.center, float(e.dxf.radius)
            _finite(path, layer, e, c.x, c.y, r, e.dxf.start_angle, e.dxf.end_angle)
            sp, ep = e.start_point, e.end_point
            ends = ((sp.x * scale, sp.y * scale), (ep.x * scale, ep.y * scale))
            out.swings.append(
                Swing(center=(c.x * scale, c.y * scale), radius=r * scale, ends=ends, layer=layer, handle=e.dxf.handle)
            )
        elif kind in ("TEXT", "MTEXT"):
            text = e.plain_text() if kind == "MTEXT" else e.dxf.text
            at = e.dxf.insert
            _finite(path, layer, e, at.x, at.y)
            out.texts.setdefault(role, []).append(
                Text(at=(at.x * scale, at.y * scale), text=str(text).strip(), layer=layer, handle=e.dxf.handle)
            )
        else:
            out.ignored[layer] = out.ignored.get(layer, 0) + 1
    return out


def _finite(path: Path, layer: str, e, *values: float) -> None:
    """One line naming the entity where a coordinate or a size is not a finite number: a NaN or
    an infinity parses as a number, and every step after the reader would trip over it."""
    if not all(math.isfinite(float(v)) for v in values):
        raise PlanFormatError(
            "a coordinate or size is not a finite number",
            path=str(path),
            where=f"layer {layer}, {e.dxftype()} #{e.dxf.handle}",
        )


def _line(e, layer: str, scale: float) -> Line | None:
    kind = e.dxftype()
    width = 0.0
    if kind == "LINE":
        pts = [e.dxf.start, e.dxf.end]
        closed = False
    elif kind == "LWPOLYLINE":
        pts = list(e.vertices_in_wcs())
        closed = bool(e.closed)
        width = float(e.dxf.get("const_width", 0.0) or 0.0) * scale
    else:  # POLYLINE: 2D and 3D polylines; meshes and polyface meshes are not walls
        if not (e.is_2d_polyline or e.is_3d_polyline):
            return None
        pts = list(e.points_in_wcs())
        closed = bool(e.is_closed)
    xy = [(float(p[0]) * scale, float(p[1]) * scale) for p in pts]
    if len(xy) > 2 and xy[0] == xy[-1]:
        closed, xy = True, xy[:-1]
    if len(xy) < 2:
        return None
    return Line(points=tuple(xy), closed=closed, layer=layer, handle=str(e.dxf.handle), width=width)


def _insert(e, path: Path, layer: str, role: str | None, block_kind, scale: float) -> Insert | None:
    """A door INSERT: width from the sidecar, a WIDTH attribute, or the block's extents."""
    name = str(e.dxf.name)
    kind, width = block_kind if block_kind is not None else (None, None)
    if kind == "ignore":
        return None
    if kind is None:
        kind = role if role in ("door", "exit", "entrance") else "door"
    attribs = {str(a.dxf.tag).upper(): str(a.dxf.text).strip() for a in e.attribs}
    where = f"layer {layer}, INSERT #{e.dxf.handle} (block {name})"
    if width is None and attribs.get("WIDTH"):
        try:
            width = float(attribs["WIDTH"]) * scale
        except ValueError:
            raise PlanFormatError(
                f"WIDTH attribute {attribs['WIDTH']!r} is not a number", path=str(path), where=where
            ) from None
    block = e.doc.blocks.get(name) if e.doc is not None else None
    drawn = [x for x in block if x.dxftype() not in ("ATTDEF", "TEXT", "MTEXT")] if block is not None else []
    box = dxf_bbox.extents(drawn, fast=True) if drawn else None
    m = e.matrix44()
    if box is not None and box.has_data:
        (x0, y0), (x1, y1) = (box.extmin.x, box.extmin.y), (box.extmax.x, box.extmax.y)
        sx, sy = abs(float(e.dxf.get("xscale", 1.0))), abs(float(e.dxf.get("yscale", 1.0)))
        if width is None:
            width = max((x1 - x0) * sx, (y1 - y0) * sy) * scale
        local = _anchor(x0, y0, x1, y1)
    else:
        local = (0.0, 0.0)
    if width is None or not width > 0:
        raise PlanFormatError(
            "door block has no width: give it a WIDTH attribute, draw its leaf or swing in the block, "
            "or set blocks: {" + name + ": {kind: door, width: w}} in the sidecar",
            path=str(path),
            where=where,
        )
    p = m.transform((local[0], local[1], 0.0))
    return Insert(
        anchor=(p.x * scale, p.y * scale),
        width=width,
        role=kind,
        id=attribs.get("ID") or None,
        block=name,
        layer=layer,
        handle=str(e.dxf.handle),
    )


def _anchor(x0: float, y0: float, x1: float, y1: float) -> Pt:
    """The opening's centre in block coordinates: the middle of the extents' edge nearest the origin.

    Door blocks are drawn with the opening along local x, from the block's origin (the hinge) or
    centred on it, and the swing on one side; the edge nearest the origin is the wall's, and a
    tie (a square swing from a hinge at a corner) goes to the edge along x.
    """
    edges = [
        (abs(y0), 0, ((x0 + x1) / 2, y0)),
        (abs(y1), 0, ((x0 + x1) / 2, y1)),
        (abs(x0), 1, (x0, (y0 + y1) / 2)),
        (abs(x1), 1, (x1, (y0 + y1) / 2)),
    ]
    return min(edges, key=lambda t: (round(t[0], 9), t[1]))[2]


MAX_DXF_BYTES = 256 * 2**20
"""The largest drawing read (ezdxf holds the whole file in memory)."""


def open_document(path: Path):
    """``ezdxf.readfile``, every failure a :class:`PlanFormatError` naming the file.

    The file is anyone's, so whatever the parser raises on it (a truncated file ends its tag
    stream with ``StopIteration``) is the file's fault, not ours; and it is refused above
    :data:`MAX_DXF_BYTES` before ezdxf holds it all in memory.
    """
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise PlanFormatError(f"cannot read the file: {exc.strerror or exc}", path=str(path)) from None
    if size > MAX_DXF_BYTES:
        raise PlanFormatError(
            f"{size / 2**20:.0f} MiB is more than a floor plan's drawing ({MAX_DXF_BYTES // 2**20} MiB at most): "
            "purge unused blocks and layers, or save one storey per file",
            path=str(path),
        )
    try:
        return ezdxf.readfile(str(path))
    except ezdxf.DXFStructureError as exc:
        raise PlanFormatError(f"not a readable DXF file: {_flat(exc)}", path=str(path)) from None
    except Exception as exc:  # any parser failure on untrusted input is one line
        what = f"{type(exc).__name__}: {_flat(exc)}" if str(exc).strip() else type(exc).__name__
        raise PlanFormatError(f"not a readable DXF file ({what})", path=str(path)) from None


def _flat(exc: BaseException) -> str:
    """The parser's message on one line (ezdxf quotes the offending tag, newline and all)."""
    return " ".join(str(exc).split())
