"""IFC import of three real public models: the extra layer over the built models of test_ifc_plan.py.

FZK-Haus (ArchiCAD, EXTERNAL space boundaries), the Revit duplex (IsExternal psets, four storeys,
a party wall) and IfcOpenHouse (millimetres, an unnamed storey without Elevation) are what real
exporters write; the models built in ``test_ifc_plan.py`` check the same rules everywhere, these
check that the rules still hold on real files. The module is only collected when the samples are
there (``tests/io/conftest.py``); the pytest header says whether it was and where from.
"""

from __future__ import annotations

import time

import ifcopenshell
import ifcopenshell.util.element as ifc_element
import pytest

from asi_design.core.errors import GeometryError, PlanError
from asi_design.io._ifc_model import open_model, storeys
from asi_design.io.registry import load_plan
from asi_design.plan.diff import plan_differences
from tests.io.ifc_data import missing_samples, sample_dir

if missing_samples():  # only reached when this file is named on the command line without the samples
    pytest.skip(f"public IFC samples not found in {sample_dir()} (set ASI_DESIGN_IFC_DIR)", allow_module_level=True)

IFC_DIR = sample_dir()
TIMINGS: dict[str, float] = {}


def _load(name: str, **options):
    t0 = time.perf_counter()
    plan = load_plan(IFC_DIR / name, **options)
    TIMINGS[name] = time.perf_counter() - t0
    return plan


@pytest.fixture(scope="module")
def fzk():
    return _load("AC20-FZK-Haus.ifc")


@pytest.fixture(scope="module")
def duplex():
    return _load("duplex.ifc")


@pytest.fixture(scope="module")
def duplex_level1():
    """Level 1 alone, as ``--storey`` reads it (by default the duplex is read as a building)."""
    return load_plan(IFC_DIR / "duplex.ifc", storey="Level 1")


@pytest.fixture(scope="module")
def openhouse():
    return _load("IfcOpenHouse_IFC4.ifc")


def _notes(plan, prefix: str) -> list[str]:
    return [str(n) for n in plan.provenance if str(n).startswith(prefix)]


def _space_area(plan) -> float:
    return sum(float(n.rsplit(": ", 1)[1].split()[0]) for n in _notes(plan, "space "))


def test_storeys_listed():
    """Storeys come lowest first in metres, whatever the exporter: a negative foundation level
    (duplex), German names (FZK), and an unnamed storey with no Elevation (IfcOpenHouse)."""
    got = {
        name: [
            (s.name, None if s.elevation is None else round(s.elevation, 2))
            for s in storeys(open_model(IFC_DIR / name))
        ]
        for name in ("AC20-FZK-Haus.ifc", "duplex.ifc", "IfcOpenHouse_IFC4.ifc")
    }
    assert got["AC20-FZK-Haus.ifc"] == [("Erdgeschoss", 0.0), ("Dachgeschoss", 2.7)]
    assert got["duplex.ifc"] == [("T/FDN", -1.25), ("Level 1", 0.0), ("Level 2", 3.1), ("Roof", 6.0)]
    assert got["IfcOpenHouse_IFC4.ifc"] == [("", None)]


def test_fzk_haus(fzk):
    """ArchiCAD writes no IsExternal: the EXTERNAL space boundaries find the four outer walls, the
    front door is the entrance because it opens into the Flur although the terrace door is wider."""
    assert fzk.name == "AC20-FZK-Haus: Erdgeschoss"
    assert _notes(fzk, "4 exterior walls by EXTERNAL space boundaries: Wand-Ext-ERDG-")
    assert fzk.outline.bounds == pytest.approx((0, 0, 12, 10), abs=0.01)
    assert fzk.exterior_thickness == pytest.approx(0.3, abs=0.01)
    assert len(fzk.walls) == 5 and len(fzk.doors) == 3
    assert {e.id for e in fzk.exits} == {"haustuer", "terrassentuer"}
    assert fzk.entrance.meta["name"] == "Haustuer" and fzk.entrance.at == pytest.approx((0.0, 5.0), abs=0.01)
    assert fzk.exit("terrassentuer").width > fzk.entrance.width
    assert _notes(fzk, "entrance 'haustuer': opens into space 'Flur'")
    assert len(_notes(fzk, "space ")) == 6
    assert 0.75 < _space_area(fzk) / fzk.area < 0.95  # rooms fill the floor inside the walls


def test_duplex(duplex_level1, duplex):
    """Revit's IsExternal psets decide: the exits are exactly the four external doors of Level 1,
    the three party walls stay in as interior walls, the entrance opens into a Foyer. Read alone
    (``storey=``), as the whole building's ground floor is (test_ifc_building.py reads the rest)."""
    assert [lv.id for lv in duplex.levels] == ["Level 1", "Level 2"]
    assert plan_differences(duplex_level1, duplex.building.storeys[0].plan) == []
    duplex = duplex_level1
    model = ifcopenshell.open(str(IFC_DIR / "duplex.ifc"))
    level1 = next(s for s in model.by_type("IfcBuildingStorey") if s.Name == "Level 1")
    external = {
        d.GlobalId
        for d in ifc_element.get_decomposition(level1)
        if d.is_a("IfcDoor") and ifc_element.get_pset(d, "Pset_DoorCommon", "IsExternal")
    }
    assert len(external) == 4
    assert {e.meta["GlobalId"] for e in duplex.exits} == external
    assert _notes(duplex, "7 exterior walls by Pset IsExternal")
    assert duplex.outline.bounds == pytest.approx((0, -17.8, 8.8, 0), abs=0.01)
    assert duplex.entrance.width == 1.25 and _notes(
        duplex, f"entrance {duplex.entrance.id!r}: opens into space 'Foyer'"
    )
    assert len(_notes(duplex, "space ")) == 10
    assert 0.7 < _space_area(duplex) / duplex.area < 0.95
    assert len(duplex.doors) == 2 and len(duplex.walls) >= 10  # incl. the party wall kept as an interior wall


def test_duplex_upper_level_has_no_exterior_doors():
    """``--storey`` in any case reaches Level 2, which has no exterior door: one line naming it;
    an unknown storey lists all four."""
    with pytest.raises(GeometryError, match="no exterior doors on storey 'Level 2': give --entrance or a sidecar"):
        load_plan(IFC_DIR / "duplex.ifc", storey="level 2")
    with pytest.raises(PlanError, match=r"no storey 'Level 7'.*T/FDN \[.*Level 1 \[.*Level 2 \[.*Roof \[") as exc:
        load_plan(IFC_DIR / "duplex.ifc", storey="Level 7")
    assert "\n" not in str(exc.value)


def test_ifcopenhouse_mm_and_no_elevation(openhouse):
    """Millimetres come out in metres; an unnamed storey without Elevation is still read; the
    door (no name, no pset) is an exit through its exterior host wall."""
    assert _notes(openhouse, "storey (unnamed) [") and "no elevation" in openhouse.provenance[0]
    assert _notes(openhouse, "length unit 0.001 m")
    assert openhouse.outline.bounds == pytest.approx((-5, -0.18, 5, 5.18), abs=0.01)  # metres, not mm
    assert openhouse.exterior_thickness == pytest.approx(0.36, abs=0.01)
    (e,) = openhouse.exits
    assert e.is_entrance and e.width == pytest.approx(1.0) and e.at[0] == pytest.approx(5.0, abs=0.01)
    assert (
        _notes(openhouse, f"exit {e.id!r} from door ")
        and "(exterior host wall, 1.00 m)" in _notes(openhouse, "exit ")[0]
    )


def test_convert_round_trip(fzk, tmp_path, run_cli):
    """``convert`` to YAML loses nothing the simulation sees: reading the YAML gives the same plan."""
    out = tmp_path / "fzk.yaml"
    res = run_cli("convert", IFC_DIR / "AC20-FZK-Haus.ifc", out, "--hiding-space", "Bad")
    assert res.code == 0, res.err
    back = load_plan(out)
    assert plan_differences(fzk.replace(hiding_places=back.hiding_places), back) == []
    assert back.fingerprint() == fzk.replace(hiding_places=back.hiding_places).fingerprint()
    assert [h.id for h in back.hiding_places] == ["hide-bad"]
    assert [e.meta["GlobalId"] for e in back.exits] == [e.meta["GlobalId"] for e in fzk.exits]


def test_import_times_reported(fzk, duplex, openhouse):
    """Each sample imports in under 5 s (the first load includes ifcopenshell's warm-up)."""
    print({k: round(v, 2) for k, v in TIMINGS.items()})
    assert set(TIMINGS) == {"AC20-FZK-Haus.ifc", "duplex.ifc", "IfcOpenHouse_IFC4.ifc"}
    assert all(v < 5.0 for v in TIMINGS.values()), TIMINGS


SAMPLES = ("AC20-FZK-Haus.ifc", "duplex.ifc", "IfcOpenHouse_IFC4.ifc")


@pytest.mark.parametrize("name", SAMPLES)
def test_every_sample_validates_and_evaluates(name, run_cli, tmp_path):
    """Real buildings pass: exit 0 (warnings allowed), and evaluate runs them end to end."""
    res = run_cli("validate", IFC_DIR / name)
    assert res.code == 0, res.out + res.err
    assert res.out.rstrip().endswith("OK")
    out = tmp_path / "report"
    res = run_cli("evaluate", IFC_DIR / name, "--runs", "3", "--shooter", "greedy", "--out", out, "--quiet")
    assert res.code == 0, res.err
    assert (out / "report.html").exists() and (out / "results.json").exists()


def test_sample_exits_carry_their_ifc_names(fzk, duplex, openhouse):
    """FZK's doors have real names; the duplex's are Revit type names, so its exits are named
    after the rooms they open into (the LongName, with the room number where two share it);
    IfcOpenHouse's door has no name, tag or room: 'door'."""
    assert [e.id for e in fzk.exits] == ["haustuer", "terrassentuer"]
    assert [e.meta["name"] for e in fzk.exits] == ["Haustuer", "Terrassentuer"]
    assert [e.id for e in duplex.exits] == ["foyer-a101", "foyer-b101", "living-room-b102", "living-room-a102"]
    assert [e.meta["space"] for e in duplex.exits] == ["Foyer", "Foyer", "Living Room", "Living Room"]
    assert duplex.entrance.id == "foyer-a101"
    assert [e.id for e in openhouse.exits] == ["door"]


def test_sample_hiding_places_by_usage(duplex):
    plan = load_plan(IFC_DIR / "duplex.ifc", hiding_usage=("kitchen",))
    assert [h.id for h in plan.hiding_places] == ["hide-kitchen-a103", "hide-kitchen-b103"]


def test_sample_rooms_keep_their_floor_area(fzk, duplex):
    """Every room's footprint against the area the model records: FZK-Haus's six Breps are
    exactly their GrossFloorArea; the duplex's extrusions are Revit's Area less a band along the
    outline no wider than 0.21 m (as if to the walls' centre lines), so neither warns (F132)."""
    fzk_rooms = _notes(fzk, "space ")
    assert len(fzk_rooms) == 6 and all("IfcFacetedBrep cut at z = 1.20 m" in n for n in fzk_rooms)
    for n in fzk_rooms:  # "space 'Flur' (1): 11.5 m2 (...; the model records 11.5 m2)"
        got, recorded = n.split(": ", 1)[1].split()[0], n.rsplit("the model records ", 1)[1].split()[0]
        assert got == recorded, n
    assert _notes(fzk, "IfcSpace footprints: 6 spaces, 101.4 m2 at the cut; the model records 101.4 m2")
    level1 = duplex.building.storeys[0].plan
    assert _notes(level1, "IfcSpace footprints: 10 spaces, 126.3 m2 at the cut; the model records 141.8 m2")
    assert (
        "space 'Foyer' (A101): 15.6 m2 (IfcExtrudedAreaSolid of IfcArbitraryClosedProfileDef; the model records 17.9 m2)"
        in _notes(level1, "space ")
    )
    assert not [n for p in (fzk, duplex) for n in p.provenance if getattr(n, "code", "") == "F132"]
