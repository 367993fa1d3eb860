"""Plan drawings: real PNG/SVG files, labels where a reader looks for them, clean failures."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from shapely.geometry import Point, Polygon

from asi_design.drawing.plan_view import draw_plan, figure_size
from asi_design.drawing.render import RenderError, plan_figure, render_plan
from asi_design.io.registry import load_plan
from asi_design.plan.floorplan import MAIN_ENTRANCE, Exit, FloorPlan

OFFICE_YAML = Path(__file__).resolve().parents[2] / "layouts" / "office.yaml"


@pytest.fixture(scope="module")
def office():
    return load_plan(OFFICE_YAML)


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def _drawn(plan, **kw):
    fig = Figure(figsize=figure_size(plan), dpi=60)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.05, 0.7, 0.88))
    return fig, ax, draw_plan(ax, plan, **kw)


def test_png_has_the_figure_size_and_shows_walls_and_exits(office, tmp_path):
    out = render_plan(office, tmp_path / "office.png", dpi=50)
    w_in, h_in = figure_size(office)
    w, h = _png_size(out)
    assert abs(w - w_in * 50) <= 1 and abs(h - h_in * 50) <= 1
    import matplotlib.image as mpimg

    rgb = mpimg.imread(out)[..., :3]
    dark = (rgb.max(axis=2) < 0.2).mean()  # exterior walls, text
    green = (
        (rgb[..., 1] > 0.45) & (rgb[..., 0] < 0.3) & (rgb[..., 2] < 0.55) & (rgb[..., 1] > rgb[..., 2] + 0.1)
    ).sum()  # exits
    assert 0.003 < dark < 0.2
    assert green > 50
    assert list(tmp_path.iterdir()) == [out]  # no temporary left beside it


def test_svg_is_xml_with_the_labels_as_text(office, tmp_path):
    out = render_plan(office, tmp_path / "office.svg", title="Office for review")
    root = ET.parse(out).getroot()
    assert root.tag.endswith("svg")
    text = "".join(root.itertext())
    for label in ("exit-1", "exit-6", "main entrance", "hide-3", "Office for review", "2,400 m"):
        assert label in text, label


def test_draw_plan_returns_every_label(office):
    _, _, art = _drawn(office)
    expected = set(office.exit_ids) | {"entrance", "spawn"} | {h.id for h in office.hiding_places}
    assert set(art.texts) == expected
    assert art.texts["exit-5"].get_text().splitlines() == ["exit-5", "1.2 m"]
    assert art.texts["hide-3"].get_text().splitlines() == ["hide-3", "cap 20"]
    assert art.texts["entrance"].get_text().startswith("main entrance")
    # Exit labels sit outside the building, hiding-place labels inside their room.
    for eid in office.exit_ids + ("entrance",):
        assert not office.outline.contains(Point(art.texts[eid].get_position())), eid
    for h in office.hiding_places:
        assert h.area.contains(Point(art.texts[h.id].get_position())), h.id
    x0, x1, y0, y1 = art.extent
    bx0, by0, bx1, by1 = office.outline.bounds
    assert x0 < bx0 and x1 > bx1 and y0 < by0 and y1 > by1


def test_labels_do_not_overlap(office):
    fig, _, art = _drawn(office)
    renderer = fig.canvas.get_renderer()
    boxes = {k: t.get_window_extent(renderer) for k, t in art.texts.items()}
    keys = sorted(boxes)
    clashes = [(a, b) for i, a in enumerate(keys) for b in keys[i + 1 :] if boxes[a].overlaps(boxes[b])]
    assert clashes == []


def test_labels_off_and_overlays_compose(small_plan, tmp_path):
    _, ax, art = _drawn(small_plan, labels=False, decorations=False)
    assert art.texts == {}
    assert len(ax.texts) == 0

    seen = []

    def overlay(ax, artists):
        seen.append(artists)
        (line,) = ax.plot([1, 19], [1, 9], color="red", label="shooter path")
        artists.legend_handles.append(line)

    out = render_plan(small_plan, tmp_path / "small.png", dpi=40, overlays=[overlay])
    assert out.exists() and len(seen) == 1
    assert "exit-1" in seen[0].texts
    labels = [h.get_label() for h in seen[0].legend_handles]
    assert "shooter path" in labels and "exterior wall" in labels


def test_door_swings_open_into_rooms(office):
    """Doors off a corridor swing into the room, never across the corridor."""
    _, ax, _ = _drawn(office, labels=False, decorations=False)
    (leaf_lines,) = [
        c for c in ax.collections if isinstance(c, LineCollection) and list(c.get_linewidths()) == [pytest.approx(0.9)]
    ]
    leaves = [np.asarray(seg) for seg in leaf_lines.get_segments()]  # hinge, then tip
    assert len(leaves) >= len(office.doors)
    # The north-row office doors east of the lobby open north, away from the main corridor (y 51..53).
    for x in (36.5, 42.5, 50, 56.5):
        tips = [leaf[1, 1] for leaf in leaves if abs(leaf[0, 0] - (x - 0.45)) < 1e-6 and abs(leaf[0, 1] - 53) < 1e-6]
        assert tips and all(t > 53 for t in tips), x


@pytest.mark.parametrize("name", ["plan.jpg", "missing/plan.png"])
def test_cli_bad_output_is_one_line_exit_2_and_no_file(run_cli, small_yaml, tmp_path, name):
    out = tmp_path / name
    res = run_cli("render", small_yaml, "-o", out)
    assert res.code == 2
    assert len(res.err_lines) == 1 and res.err_lines[0].startswith("asi-design: error:")
    assert str(out) in res.err_lines[0] and "Traceback" not in res.err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.yaml"]


def test_cli_output_without_a_suffix_is_a_folder(run_cli, small_yaml, tmp_path):
    """``--out DIR`` (a path without a suffix, as ``-o plan`` now is): the image is named after the plan."""
    res = run_cli("render", small_yaml, "-o", tmp_path / "plan", "--dpi", "40")
    assert res.code == 0, res.err
    assert (tmp_path / "plan" / "small.png").read_bytes().startswith(b"\x89PNG")


def test_cli_renders_pdf_and_png(run_cli, small_yaml, tmp_path):
    res = run_cli("render", small_yaml, "-o", tmp_path / "small.png", "--dpi", "40")
    assert res.code == 0, res.err
    assert "wrote" in res.out
    size, expected = _png_size(tmp_path / "small.png"), [v * 40 for v in figure_size(load_plan(small_yaml))]
    assert all(abs(a - b) <= 1 for a, b in zip(size, expected)), (size, expected)
    res = run_cli("render", small_yaml, "-o", tmp_path / "small.pdf")
    assert res.code == 0, res.err
    assert (tmp_path / "small.pdf").read_bytes()[:5] == b"%PDF-"


def test_render_error_names_the_file(small_plan, tmp_path):
    with pytest.raises(RenderError, match=r"plan\.gif.*unknown image format '\.gif'"):
        render_plan(small_plan, tmp_path / "plan.gif")
    with pytest.raises(RenderError, match="dpi"):
        render_plan(small_plan, tmp_path / "plan.png", dpi=0)
    assert list(tmp_path.iterdir()) == []


def test_same_plan_same_bytes(office, tmp_path):
    a = render_plan(office, tmp_path / "a.svg").read_bytes()
    b = render_plan(office, tmp_path / "b.svg").read_bytes()
    assert a == b


def test_cli_draws_design_elements_with_legend_entries(run_cli, tmp_path):
    import matplotlib.image as mpimg

    from asi_design.elements.apply import apply_elements
    from asi_design.plan.floorplan import ElementSpec

    wings = OFFICE_YAML.parents[1] / "examples" / "office_wing_walls.yaml"
    res = run_cli("render", wings, "-o", tmp_path / "wings.png", "--dpi", "60")
    assert res.code == 0, res.err
    rgb = mpimg.imread(tmp_path / "wings.png")[..., :3]
    orange = (abs(rgb - [0x8C / 255, 0x56 / 255, 0x4B / 255]).max(axis=2) < 0.08).sum()  # the wing-wall colour
    assert orange > 40, orange
    plan = apply_elements(load_plan(wings))
    assert len(plan.obstacles) == len(load_plan(wings).obstacles) + 10
    labels = [h.get_label() for h in _drawn(plan)[2].legend_handles]
    assert "wing wall \u00d7 10" in labels and "obstacle, blocks sight" in labels
    specs = (
        ElementSpec(kind="glazed_partition", params={"path": [[27, 30], [33, 30]]}),
        ElementSpec(kind="lockable_room", params={"hiding_place": "hide-1", "delay": 10}),
    )
    mixed = apply_elements(load_plan(OFFICE_YAML).replace(elements=specs))
    labels = [h.get_label() for h in _drawn(mixed)[2].legend_handles]
    assert "glazed partition (stops people, not sight) \u00d7 1" in labels
    assert "lockable door (locks against the shooter)" in labels
    assert "blocks the shooter only" not in labels  # the lock band has its own entry


def test_render_plan_applies_the_plans_design_elements(tmp_path):
    import matplotlib.image as mpimg

    from asi_design.elements.apply import apply_elements

    wings = load_plan(OFFICE_YAML.parents[1] / "examples" / "office_wing_walls.yaml")
    assert wings.elements and apply_elements(wings) is not wings
    raw = render_plan(wings, tmp_path / "raw.png", dpi=60)
    applied = render_plan(apply_elements(wings), tmp_path / "applied.png", dpi=60)
    bare = render_plan(wings.replace(elements=()), tmp_path / "bare.png", dpi=60)
    assert raw.read_bytes() == applied.read_bytes()
    rgb = mpimg.imread(raw)[..., :3]
    orange = (abs(rgb - [0x8C / 255, 0x56 / 255, 0x4B / 255]).max(axis=2) < 0.08).sum()  # the wing-wall colour
    assert orange > 40, orange
    assert raw.read_bytes() != bare.read_bytes()


@pytest.mark.parametrize(
    "size", [(8.8, 17.8), (60.0, 5.0), (5.0, 60.0), (30.0, 20.0)], ids=["duplex", "long", "tall", "room"]
)
def test_every_label_stays_inside_the_image(size):
    """Long exit names at every edge and corner (what IFC imports used to give) stay inside the
    plan's axes, hence inside the image and clear of the legend, whatever the plan's shape."""
    w, h = size
    names = ["m-single-glass-1-171853", "m-single-glass-1-171975", "m-double-flush-183872", "m-double-flush-183873"]
    exits = (
        Exit(id="m-single-flush-146596-front-door", role=MAIN_ENTRANCE, at=(0, h / 2), width=1.2),
        Exit(id=names[0], at=(w, 0.6), width=0.8),
        Exit(id=names[1], at=(w, h - 0.6), width=0.8),
        Exit(id=names[2], at=(0.7, 0), width=0.8),
        Exit(id=names[3], at=(w - 0.7, h), width=0.8),
    )
    plan = FloorPlan(name="edges", outline=Polygon([(0, 0), (w, 0), (w, h), (0, h)]), exits=exits)
    fig, artists = plan_figure(plan)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    (ax,) = list(fig.axes)
    box, page = ax.get_window_extent(r), fig.bbox
    assert {f"{n}" for n in names} <= set(artists.texts)
    for key, text in artists.texts.items():
        b = text.get_window_extent(r)
        assert box.x0 - 0.5 <= b.x0 and b.x1 <= box.x1 + 0.5 and box.y0 - 0.5 <= b.y0 and b.y1 <= box.y1 + 0.5, key
        assert page.x0 <= b.x0 and b.x1 <= page.x1 and page.y0 <= b.y0 and b.y1 <= page.y1, key
