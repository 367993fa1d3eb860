"""Reading a USD stage: which prim is what, and its geometry in metres, z-up.

:func:`open_stage` opens the stage and :func:`collect` tags every gprim with a role (see
:mod:`.usd_plan` for the rules and their order) and converts tagged gprims to triangle meshes in
plan coordinates (:mod:`._mesh`); :mod:`._usd_assemble` turns those sections and footprints into a
:class:`FloorPlan`, and :func:`asi_design.io.usd_plan.read_usd` ties the two together.

A building stage holds each storey under a prim labelled ``storey`` and each stair as a prim
labelled ``stair`` (:data:`STRUCTURE`); :func:`structure` finds them, and each storey is then
collected on its own through :meth:`StageReader.within`, as if it were a one-storey stage.
"""

from __future__ import annotations

import copy
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from pxr import Sdf, Tf, Usd, UsdGeom

from asi_design.core.diagnostics import Issue, issue
from asi_design.core.errors import PlanFormatError
from asi_design.core.registry import suggest
from asi_design.io._mesh import TriMesh

__all__ = [
    "CUT_HEIGHT",
    "ELEVATOR",
    "ROLES",
    "SPACE",
    "STAIR",
    "STOREY",
    "STRUCTURE",
    "TAXONOMY",
    "Feature",
    "StageReader",
    "Structure",
    "Tag",
    "collect",
    "gprims",
    "open_stage",
    "stage_notes",
    "structure",
    "tf_reason",
]

TAXONOMY = "asi"
ROLES = (
    "exterior_wall",
    "interior_wall",
    "door",
    "exit",
    "main_entrance",
    "hiding_place",
    "obstacle",
    "shooter_spawn",
)
CUT_HEIGHT = 1.2  # metres above the storey floor at which walls are cut
STOREY, STAIR, ELEVATOR = "storey", "stair", "elevator"
STRUCTURE = (STOREY, STAIR, ELEVATOR)
"""``asi`` labels of a building stage's parts rather than of plan features: a ``storey`` prim
holds one storey's features (its label tags none of them), a ``stair`` prim is a stair."""

# Roles only foreign files produce: decided later from where the prim sits.
WALL = "wall"  # exterior or interior by whether it forms the outer face
OPENING = "opening"  # a door that becomes an exit when it sits in an exterior wall
IGNORE = "ignore"  # recognised as not part of the plan (floor, window)
SPACE = "space"  # a room volume (IfcSpace): not geometry of the plan, but rooms to pick hiding places from

RULE_ASI, RULE_CLASS, RULE_IFC, RULE_SEMANTIC, RULE_NAME = (
    "asi label",
    "class label",
    "ifc:class",
    "semantic data",
    "prim name",
)
_RULES = (RULE_ASI, RULE_CLASS, RULE_IFC, RULE_SEMANTIC, RULE_NAME)

_TIME = Usd.TimeCode.EarliestTime()  # default value, or the first sample of animated attributes
_PREDICATE = Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)
_FAR_M = 1e7  # m from the origin: no building stands beyond that, even in map coordinates
_Y_UP = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)

_WORDS = {  # class labels and legacy semantic data, normalised to lower_snake_case
    **dict.fromkeys(("exterior_wall", "external_wall", "outer_wall", "outside_wall", "facade"), "exterior_wall"),
    **dict.fromkeys(("interior_wall", "internal_wall", "inner_wall", "partition", "partition_wall"), "interior_wall"),
    **dict.fromkeys(("wall", "walls", "curtain_wall"), WALL),
    **dict.fromkeys(("door", "doors", "doorway", "opening"), OPENING),
    **dict.fromkeys(("exit", "fire_exit", "emergency_exit", "exterior_door", "external_door"), "exit"),
    **dict.fromkeys(("main_entrance", "entrance", "entry", "main_entry"), "main_entrance"),
    **dict.fromkeys(("hiding_place", "shelter", "safe_room", "panic_room"), "hiding_place"),
    **dict.fromkeys(
        ("obstacle", "furniture", "table", "desk", "chair", "sofa", "shelf", "cabinet", "column", "pillar", "counter"),
        "obstacle",
    ),
    # a lift shaft in a stage from another tool: geometry that blocks (asi-design's own stages
    # label a building's elevators "elevator", a structure label, read by assemble_building)
    **dict.fromkeys(("elevator", "lift", "elevator_shaft", "lift_shaft"), "obstacle"),
    **dict.fromkeys(("shooter_spawn", "spawn"), "shooter_spawn"),
    # "results": what asi-design writes over a plan (results.usda), never part of it
    **dict.fromkeys(
        ("floor", "ground", "ceiling", "roof", "slab", "window", "stairs", "light", "lamp", "results"), IGNORE
    ),
    **dict.fromkeys(("space", "room"), SPACE),
}
_IFC = {
    "ifcdoor": OPENING,
    "ifcdoorstandardcase": OPENING,
    "ifccolumn": "obstacle",
    "ifcfurnishingelement": "obstacle",
    "ifcfurniture": "obstacle",
    "ifctransportelement": "obstacle",  # a lift car or escalator: geometry, never a way out
    "ifcspace": SPACE,
    **dict.fromkeys(
        (
            "ifcslab",
            "ifcwindow",
            "ifcroof",
            "ifccovering",
            "ifcstair",
            "ifcstairflight",
            "ifcrailing",
            "ifcopeningelement",
            "ifcbeam",
            "ifcsite",
            "ifcbuilding",
            "ifcbuildingstorey",
        ),
        IGNORE,
    ),
}
_NAMES = [
    (re.compile(p, re.I), role)
    for p, role in (
        (r"^(ext(erior|ernal)?[_\- ]?walls?|walls?[_\- ]?ext(erior|ernal)?|facade)", "exterior_wall"),
        (r"^(int(erior|ernal)?[_\- ]?walls?|walls?[_\- ]?int(erior|ernal)?|partition)", "interior_wall"),
        (r"^walls?", WALL),
        (r"^(main[_\- ]?)?(entrance|entry)", "main_entrance"),
        (r"^((fire|emergency)[_\- ]?)?exits?", "exit"),
        (r"^doors?", OPENING),
        (r"^(hid(e|ing)|shelter|safe[_\- ]?room)", "hiding_place"),
        (r"^(obstacle|furniture|desk|table|column|pillar|chair|shelf|cabinet)", "obstacle"),
        (r"^(shooter|spawn)", "shooter_spawn"),
        (r"^(floor|ground|ceiling|roof|slab|window)", IGNORE),
    )
]
_LEGACY = re.compile(r"^semantic:(.+):params:semanticData$")


@dataclass
class Tag:
    """Why a gprim is what it is: the role, the rule, and the prim that carries the tag."""

    role: str
    rule: str
    carrier: Usd.Prim
    detail: str = ""


@dataclass(eq=False)
class Feature:
    """One plan feature: a tag, the prim that names it, its gprims and their meshes in plan coordinates."""

    tag: Tag
    prim: Usd.Prim
    meshes: list = field(default_factory=list)  # TriMesh, or trimesh.Trimesh for implicit shapes
    gprims: list[Usd.Prim] = field(default_factory=list)

    @property
    def where(self) -> str:
        return str(self.prim.GetPath())

    def note(self, role: str | None = None, extra: str = "") -> str:
        t = self.tag
        on = f" on {t.carrier.GetPath()}" if t.carrier != self.prim else ""
        bits = "; ".join(b for b in (f"{t.rule}{on}{t.detail}", extra) if b)
        return f"{self.where}: {role or t.role} ({bits})"


class StageReader:
    """A stage with its unit/axis conversion, role tagging and typed ``asi:`` attribute access."""

    def __init__(self, stage: Usd.Stage, path: Path):
        self.stage, self.path = stage, str(path)
        self.mpu = float(UsdGeom.GetStageMetersPerUnit(stage))
        if not (self.mpu > 0 and math.isfinite(self.mpu)):
            raise PlanFormatError(f"metersPerUnit must be positive, got {self.mpu}", path=self.path)
        self.up = str(UsdGeom.GetStageUpAxis(stage))
        self.to_plan = (_Y_UP if self.up == "Y" else np.eye(4)) @ np.diag([self.mpu] * 3 + [1.0])
        self.xforms = UsdGeom.XformCache(_TIME)
        self.root = stage.GetDefaultPrim() or next(iter(stage.GetPseudoRoot().GetChildren()), None)
        self.scope = stage.GetPseudoRoot()  # what collect traverses
        self._memo: dict[tuple[str, str], tuple[str, str] | None] = {}

    def within(self, prim: Usd.Prim) -> StageReader:
        """This reader confined to ``prim``'s subtree, with ``prim`` as its root: one storey of a building.

        The storey is then read exactly as a one-storey stage is: its plan-level attributes
        (``asi:occupants``, the thicknesses) come from ``prim``, and ids and names stop there.
        The unit conversion, the transform cache and the tag memo are shared, since a prim's
        role does not depend on which storey asks.
        """
        sub = copy.copy(self)
        sub.root = sub.scope = prim
        return sub

    # ----------------------------------------------------------------- attributes
    def error(self, message: str, prim: Usd.Prim | None = None, attr: str | None = None) -> PlanFormatError:
        where = None if prim is None else str(prim.GetPath()) + (f".{attr}" if attr else "")
        return PlanFormatError(message, path=self.path, where=where)

    def lookup(self, prim: Usd.Prim | None, name: str, *, inherit: bool = True) -> tuple[Any, Usd.Prim | None]:
        """The authored value of ``name`` on ``prim`` or (``inherit``) its nearest ancestor that has one."""
        while prim is not None and prim.IsValid() and not prim.IsPseudoRoot():
            attr = prim.GetAttribute(name)
            if attr and attr.HasAuthoredValue():
                return attr.Get(_TIME), prim
            if not inherit:
                break
            prim = prim.GetParent()
        return None, None

    def number(self, prim, name, *, length=False, integer=False, positive=False, inherit=True):
        value, owner = self.lookup(prim, name, inherit=inherit)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.error(f"expected a number, got {value!r}", owner, name)
        if integer and float(value) != int(value):
            raise self.error(f"expected a whole number, got {value!r}", owner, name)
        if positive and value <= 0:
            raise self.error(f"must be positive, got {value!r}", owner, name)
        if integer:
            return int(value)
        return float(value) * (self.mpu if length else 1.0)

    def text(self, prim, name, *, inherit=True) -> str | None:
        value, owner = self.lookup(prim, name, inherit=inherit)
        if value is None:
            return None
        if not isinstance(value, str) or not value.strip():
            raise self.error(f"expected a non-empty string, got {value!r}", owner, name)
        return value.strip()

    def flag(self, prim, name, default: bool) -> bool:
        value, owner = self.lookup(prim, name)
        if value is None:
            return default
        if not isinstance(value, bool):
            raise self.error(f"expected true or false, got {value!r}", owner, name)
        return value

    def json_attr(self, prim, name) -> Any:
        text = self.text(prim, name, inherit=False)
        if text is None:
            return None
        try:
            return json.loads(text)
        except ValueError as exc:
            raise self.error(f"not valid JSON ({exc})", prim, name) from None

    def point(self, prim, name) -> tuple[float, float] | None:
        """A stage-space point attribute (``asi:at``) as plan x, y."""
        value, owner = self.lookup(prim, name, inherit=False)
        if value is None:
            return None
        try:
            v = [float(c) for c in value] + [0.0]
        except (TypeError, ValueError):
            raise self.error(f"expected a point, got {value!r}", owner, name) from None
        if len(v) < 3 or not all(map(math.isfinite, v)):
            raise self.error(f"expected a point, got {value!r}", owner, name)
        p = self.to_plan @ np.array(v[:3] + [1.0])
        return (float(p[0]), float(p[1]))

    # ----------------------------------------------------------------- roles
    def tag(self, prim: Usd.Prim) -> Tag | None:
        """The first rule, in priority order, that tags ``prim`` or its nearest ancestor."""
        chain = []
        p = prim
        while p.IsValid() and not p.IsPseudoRoot():
            chain.append(p)
            p = p.GetParent()
        for rule in _RULES:
            for p in chain:
                key = (str(p.GetPath()), rule)
                if key not in self._memo:
                    self._memo[key] = self._direct(p, rule)
                found = self._memo[key]
                if found is not None:
                    return Tag(role=found[0], rule=rule, carrier=p, detail=found[1])
        return None

    def _direct(self, prim: Usd.Prim, rule: str) -> tuple[str, str] | None:
        if rule == RULE_ASI:
            labels = _labels(prim, TAXONOMY)
            known = ROLES + STRUCTURE
            for lab in labels:
                if lab not in known:
                    raise self.error(
                        f"unknown {TAXONOMY} label {lab!r}{suggest(lab, list(known))} "
                        f"(expected one of {', '.join(known)})",
                        prim,
                        f"semantics:labels:{TAXONOMY}",
                    )
            if len(set(labels)) > 1:
                raise self.error(f"conflicting {TAXONOMY} labels {labels}", prim, f"semantics:labels:{TAXONOMY}")
            # a storey's label groups its features without tagging them: its floor slab stays a
            # "floor" (class label) and an untagged mesh in it stays untagged
            return (labels[0], "") if labels and labels[0] != STOREY else None
        if rule == RULE_CLASS:
            return _from_words(_labels(prim, "class"))
        if rule == RULE_IFC:
            return self._ifc(prim)
        if rule == RULE_SEMANTIC:
            words = []
            for attr in prim.GetAttributes():
                m = _LEGACY.match(attr.GetName())
                if m:
                    kind = prim.GetAttribute(f"semantic:{m.group(1)}:params:semanticType").Get(_TIME)
                    if kind in (None, "", "class"):
                        words.append(str(attr.Get(_TIME) or ""))
            return _from_words(words)
        for pattern, role in _NAMES:
            if pattern.match(prim.GetName()):
                return role, ""
        return None

    def _ifc(self, prim: Usd.Prim) -> tuple[str, str] | None:
        value = prim.GetAttribute("ifc:class").Get(_TIME) if prim.HasAttribute("ifc:class") else None
        if not isinstance(value, str) or not value:
            return None
        cls = value.strip().lower()
        external = None
        for attr in prim.GetAttributes():
            if attr.GetName().split(":")[-1].lower() == "isexternal":
                v = attr.Get(_TIME)
                external = v if isinstance(v, bool) else str(v).strip(". ").lower() in ("true", "t", "1", "yes")
        detail = f" {value.strip()!r}" + ("" if external is None else f", IsExternal={external}")
        if cls.startswith(("ifcwall", "ifccurtainwall")):
            role = WALL if external is None else ("exterior_wall" if external else "interior_wall")
            return role, detail
        ifc_role = _IFC.get(cls)
        if ifc_role == OPENING and external is not None:
            ifc_role = "exit" if external else "door"
        return (ifc_role, detail) if ifc_role else None

    # ----------------------------------------------------------------- geometry
    def mesh(self, prim: Usd.Prim):
        """The gprim as a triangle mesh in plan coordinates (metres, z-up), or None if it has no area."""
        try:
            mesh = _local_mesh(prim, self)
        except (TypeError, ValueError) as exc:  # an attribute of the wrong type (a "double0 size")
            raise self.error(f"geometry attributes are not numbers of the right type ({exc})", prim) from None
        if mesh is None or len(mesh.faces) == 0:
            return None
        world = np.array(self.xforms.GetLocalToWorldTransform(prim), dtype=float).T  # USD: row vectors
        mesh.apply_transform(self.to_plan @ world)
        v = mesh.vertices
        if not np.isfinite(v).all():
            raise self.error("points are not finite numbers (nan or inf) once transformed", prim)
        if np.abs(v).max() >= _FAR_M:
            raise self.error(
                f"points {np.abs(v).max():.3g} m from the origin; expected a building "
                "(a broken transform, or wrong units?)",
                prim,
            )
        return mesh


def _labels(prim: Usd.Prim, taxonomy: str) -> list[str]:
    attr = prim.GetAttribute(f"semantics:labels:{taxonomy}")
    if not attr:
        return []
    value = attr.Get(_TIME)
    if not isinstance(value, (list, tuple)) and not hasattr(value, "__len__"):
        return []  # not a token array (a broken type in the file; the parser warned about it)
    return [str(v).strip() for v in value or () if str(v).strip()]


def _from_words(words: list[str]) -> tuple[str, str] | None:
    for w in words:
        role = _WORDS.get(re.sub(r"[\s\-]+", "_", w.strip().lower()))
        if role:
            return role, f" {w!r}"
    return None


def _axis_rotation(axis: str) -> np.ndarray:
    """Turns trimesh's z-aligned primitives onto a USD ``axis``."""
    import trimesh

    if axis == "X":
        return trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0])
    if axis == "Y":
        return trimesh.transformations.rotation_matrix(-math.pi / 2, [1, 0, 0])
    return np.eye(4)


def _local_mesh(prim: Usd.Prim, reader: StageReader):
    """The gprim's own triangles: a :class:`TriMesh` for a Mesh, a ``trimesh`` shape for the implicit ones."""

    def get(attr):
        return attr.Get(_TIME)

    if prim.IsA(UsdGeom.Mesh):
        m = UsdGeom.Mesh(prim)
        points = np.asarray(get(m.GetPointsAttr()) or [], dtype=float).reshape(-1, 3)
        counts = np.asarray(get(m.GetFaceVertexCountsAttr()) or [], dtype=np.int64)
        index = np.asarray(get(m.GetFaceVertexIndicesAttr()) or [], dtype=np.int64)
        if len(points) == 0 or len(counts) == 0:
            return None
        if counts.min() < 0 or counts.sum() != len(index) or index.min() < 0 or index.max() >= len(points):
            raise reader.error("mesh topology does not match its points (faceVertexCounts/Indices)", prim)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        ntri = np.clip(counts - 2, 0, None)
        face = np.repeat(np.arange(len(counts)), ntri)
        k = np.arange(int(ntri.sum())) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
        first = starts[face]
        tris = np.stack([index[first], index[first + k], index[first + k + 1]], axis=1)
        return TriMesh(points, tris) if len(tris) else None
    import trimesh  # 0.25-0.45 s to import: only implicit shapes (cubes, spheres, ...) need it

    if prim.IsA(UsdGeom.Cube):
        s = float(get(UsdGeom.Cube(prim).GetSizeAttr()))
        return trimesh.creation.box(extents=[s, s, s])
    if prim.IsA(UsdGeom.Sphere):
        return trimesh.creation.icosphere(subdivisions=2, radius=float(get(UsdGeom.Sphere(prim).GetRadiusAttr())))
    for schema, make in (
        (UsdGeom.Cylinder, lambda r, h: trimesh.creation.cylinder(radius=r, height=h, sections=32)),
        (
            UsdGeom.Cone,
            lambda r, h: trimesh.creation.cone(radius=r, height=h, sections=32).apply_translation([0, 0, -h / 2]),
        ),
        (UsdGeom.Capsule, lambda r, h: trimesh.creation.capsule(height=h, radius=r)),
    ):
        if prim.IsA(schema):
            g = schema(prim)
            mesh = make(float(get(g.GetRadiusAttr())), float(get(g.GetHeightAttr())))
            return mesh.apply_transform(_axis_rotation(str(get(g.GetAxisAttr()))))
    return None  # curves, points, volumes: nothing to cut


def open_stage(path: Path) -> Usd.Stage:
    try:
        cached = Sdf.Layer.Find(str(path))
        if cached is not None and not cached.dirty:
            cached.Reload()  # the file may have been rewritten since this process last read it
        stage = Usd.Stage.Open(str(path))
    except Tf.ErrorException as exc:
        raise PlanFormatError(f"not a readable USD stage: {tf_reason(exc, path)}", path=str(path)) from None
    if stage is None:
        raise PlanFormatError("not a readable USD stage", path=str(path))
    return stage


def tf_reason(exc: Exception, path: Path) -> str:
    """The first quoted reason in a Tf error, without the C++ location noise."""
    try:
        full = str(exc)
    except UnicodeDecodeError:  # the message quotes bytes of the file that are not UTF-8
        return "the file is not valid UTF-8 text"
    reasons = re.findall(r" : '(.*?)'\s*$", full, flags=re.M | re.S) or re.findall(r"'(.+?)'", full)
    text = (reasons[0] if reasons else full).strip()
    for name in (str(Path(path).resolve()), str(path), Path(path).name):
        text = text.replace(f"@{name}@", "").replace(name, "")
    text = text.replace("<> ", "").lstrip(":@ ")
    return " ".join(text.split()) or "unknown error"


def collect(reader: StageReader, *, geometry: bool = True) -> tuple[list[Feature], list[str | Issue]]:
    """Every tagged gprim, grouped into features, in stage order; plus notes on how prims were
    tagged and findings (``F11x`` issues) on what was skipped or defaulted.

    With ``geometry=False`` no mesh is built (``Feature.meshes`` stays empty, ``Feature.gprims``
    lists the prims): for a caller that needs the features' prims, not their shapes (the results
    layer), and then features whose gprims have no surface are kept too.
    """
    features: dict[str, Feature] = {}
    notes: list[str | Issue] = stage_notes(reader) if reader.scope.IsPseudoRoot() else []
    labelled: dict[str, list] = {}  # asi-labelled carriers: one note each, not one per prim below
    untagged = 0
    for prim in gprims(reader.scope):
        tag = reader.tag(prim)
        if tag is None:
            untagged += 1
            continue
        if tag.role in (IGNORE, STAIR, ELEVATOR):  # the building's (structure), not one storey's
            continue
        if tag.rule == RULE_ASI:
            labelled.setdefault(str(tag.carrier.GetPath()), [tag.role, 0])[1] += 1
        root = _feature_root(reader, prim, tag)
        feature = features.setdefault(str(root.GetPath()), Feature(tag=tag, prim=root))
        feature.gprims.append(prim)
        if not geometry:
            continue
        mesh = reader.mesh(prim)
        if mesh is None:
            notes.append(issue("F111", str(prim.GetPath()), f"{tag.role} has no surface geometry, ignored"))
            continue
        feature.meshes.append(mesh)
    if untagged:
        notes.append(issue("F112", "", f"{untagged} untagged gprim(s) ignored"))
    notes[:0] = [
        f"{where}: {role} ({RULE_ASI}{f', {n} prims' if n > 1 else ''})" for where, (role, n) in labelled.items()
    ]
    return [f for f in features.values() if f.meshes or not geometry], notes


def stage_notes(reader: StageReader) -> list[str | Issue]:
    """Findings on the stage as a whole (``F110``: units or up axis not authored)."""
    notes: list[str | Issue] = []
    if not UsdGeom.StageHasAuthoredMetersPerUnit(reader.stage):
        notes.append(issue("F110", "metersPerUnit", f"not set; USD's default {reader.mpu:g} m per unit is used"))
    if not reader.stage.HasAuthoredMetadata("upAxis"):
        notes.append(issue("F110", "upAxis", f"not set; USD's default {reader.up} is used"))
    return notes


def gprims(top: Usd.Prim) -> list[Usd.Prim]:
    """The gprims at and below ``top`` that are drawn (not invisible, not guides), in stage order."""
    out = []
    for prim in Usd.PrimRange(top, _PREDICATE):
        if not prim.IsA(UsdGeom.Gprim):
            continue
        img = UsdGeom.Imageable(prim)
        if img.ComputeVisibility(_TIME) == UsdGeom.Tokens.invisible or img.ComputePurpose() == UsdGeom.Tokens.guide:
            continue
        out.append(prim)
    return out


class Structure(NamedTuple):
    """A building stage's parts above its features: the ``storey``, ``stair`` and ``elevator`` prims."""

    storeys: list[Usd.Prim]
    stairs: list[Usd.Prim]
    elevators: list[Usd.Prim]


def structure(reader: StageReader) -> Structure:
    """The stage's ``storey``, ``stair`` and ``elevator`` prims in stage order; empty lists for a one-storey stage.

    A building stage keeps every feature in a storey, so what the reader makes of each storey is
    what a one-storey stage of the same contents gives; a feature outside all of them would
    belong to no storey and is refused rather than dropped.

    Raises:
        PlanFormatError: a storey inside another, a stair or elevator inside another, stairs or
            elevators without any storey, or an ``asi``-labelled feature outside every storey
            (each naming the prim).
    """
    storeys: list[Usd.Prim] = []
    stairs: list[Usd.Prim] = []
    elevators: list[Usd.Prim] = []
    groups = {STOREY: storeys, STAIR: stairs, ELEVATOR: elevators}
    for prim in Usd.PrimRange(reader.stage.GetPseudoRoot(), _PREDICATE):
        labels = _labels(prim, TAXONOMY)
        kind = next((k for k in STRUCTURE if k in labels), None)
        if kind is None:
            continue
        reader._direct(prim, RULE_ASI)  # an unknown or a second label: the error names the prim
        group = groups[kind]
        outer = next((p for p in group if prim.GetPath().HasPrefix(p.GetPath())), None)
        if outer is not None:
            raise reader.error(f"a {kind} inside {kind} {outer.GetPath()}; {kind}s do not nest", prim)
        group.append(prim)
    if (stairs or elevators) and not storeys:
        raise reader.error(
            f"a{'' if stairs else 'n'} {'stair' if stairs else 'elevator'}, but no prim is labelled storey; a "
            "building stage holds each storey's features under a prim labelled storey "
            f"(taxonomy {TAXONOMY!r})",
            (stairs or elevators)[0],
        )
    if storeys:
        inside = [p.GetPath() for p in storeys + stairs + elevators]
        for prim in gprims(reader.stage.GetPseudoRoot()):
            if any(prim.GetPath().HasPrefix(p) for p in inside):
                continue
            tag = reader.tag(prim)
            if tag is not None and tag.rule == RULE_ASI and tag.role in ROLES:
                raise reader.error(
                    f"{tag.role} outside every storey prim; in a building stage each feature lies under "
                    "the prim of its storey (label storey)",
                    prim,
                )
    return Structure(storeys, stairs, elevators)


def _feature_root(reader: StageReader, prim: Usd.Prim, tag: Tag) -> Usd.Prim:
    """Which prim one feature is: walls are cut per gprim; an ``asi:id`` groups the gprims below it.

    Foreign tags name objects (an ``IfcDoor`` with leaf and frame meshes is one door), except a
    plural prim name (``Doors``), which names a group whose children are the objects.
    """
    if tag.role in ("exterior_wall", "interior_wall", WALL):
        return prim
    _, owner = reader.lookup(prim, "asi:id")
    if owner is not None and owner != reader.root:
        return owner
    carrier = tag.carrier
    if tag.rule == RULE_ASI or carrier == prim:
        return prim
    if tag.rule == RULE_NAME and carrier.GetName().lower().endswith("s"):
        p = prim
        while p.GetParent() != carrier:
            p = p.GetParent()
        return p
    return carrier
