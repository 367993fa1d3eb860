"""What a variant's USD results layer shows, as plain data: paths, harms, the heat map, exits, rates.

The report stage holds the runs and their summaries but may not import pxr: only
:mod:`asi_design.io` does. So this module turns one variant's runs into a plain dictionary
(lists and numbers in plan metres, z-up) and the command line hands it, with the variant's
plan, to :func:`asi_design.io.results_layer.write_results_layer`, which writes
``results.usda`` as a layer over the plan. Every number in it is one of ``results.json``'s
(the rates, their CIs, exit and hiding-place use) or one of the stored records' (paths, harm
positions and times); the heat map is the report's ``harm_heatmap`` figure's, cell for cell.
Sight exposure per cell would need what the simulator does not keep (each occupant's position
and the shooter's heading every step), so the layer carries the runs' mean exposure only.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.analysis.summary import RATES, VariantRuns, by_storey
from asi_design.drawing.comparison import harm_density
from asi_design.plan.floorplan import FloorPlan
from asi_design.plan.geometry import simplify_track

__all__ = [
    "HEATMAP_BIN_M",
    "LAYER_FORMAT",
    "PATH_TOLERANCE_M",
    "LayerWriter",
    "layer_data",
    "variant_folders",
    "write_layers",
]

LAYER_FORMAT = 1
HEATMAP_BIN_M = 1.5  # the report's harm_heatmap cells
PATH_TOLERANCE_M = 0.05  # how far a layer's thinned shooter path may stray from the stored one

LayerWriter = Callable[[Path, FloorPlan, Mapping[str, Any]], Path]
"""``writer(path, plan, data) -> path``: writes ``data`` (:func:`layer_data`) as a USD layer over ``plan``."""


def _mean_ci(s: Mapping[str, Any]) -> dict[str, Any]:
    return {"mean": s.get("mean"), "ci95": list(s.get("ci95", [None, None]))}


def layer_data(vr: VariantRuns, summary: Mapping[str, Any], *, results_json: str, seed: int) -> dict[str, Any]:
    """One variant's results layer as plain data (``vr`` with its records loaded).

    Args:
        summary: the variant's :func:`~asi_design.analysis.summary.summarise`, as results.json stores it.
        results_json: where results.json lies, relative to the layer.
    """
    v = vr.variant
    records = vr.records or []
    paths = []
    for r in records:
        xy = np.asarray(r.shooter_trajectory, float).reshape(-1, 2)
        t = np.arange(len(xy)) * float(r.trajectory_dt)
        keep = simplify_track(xy, t, tolerance=PATH_TOLERANCE_M) if len(xy) else np.zeros(0, int)
        paths.append(
            {
                "run_index": int(r.run_index),
                "seed": int(r.episode_key),
                "harmed": int(r.harmed),
                "duration": float(r.duration),
                "t": t[keep].tolist(),  # Python floats, as float() of each gives
                "xy": xy[keep].tolist(),
            }
        )
    hx, ht, hr = [], [], []
    for r in records:
        for p, when in zip(r.harm_positions, r.harm_times):
            hx.append([float(p[0]), float(p[1])])
            ht.append(float(when))
            hr.append(int(r.run_index))
    x0, y0, x1, y1 = v.plan.outline.bounds
    dens, extent = harm_density(records, (x0, y0, x1, y1), HEATMAP_BIN_M)
    metrics = summary.get("metrics", {})
    times = {
        name: summary.get(key, {}).get("mean")
        for key, name in (
            ("time_to_first_harm", "time_to_first_harm_s"),
            ("evacuated_50_s", "evacuated_50_s"),
            ("evacuated_90_s", "evacuated_90_s"),
            ("duration_s", "duration_s"),
        )
    }
    return {
        "format": LAYER_FORMAT,
        "variant": vr.name,
        "runs": vr.n,
        "seed": int(seed),
        "results_json": results_json,
        "rates": {k: _mean_ci(metrics[k]) for k in RATES if k in metrics},
        "metrics": {k: _mean_ci(m) for k, m in metrics.items() if k not in RATES},
        "times": times,
        "exits": {
            e.id: {
                "evacuees_per_run": summary["exits_used"].get(e.id, {}).get("mean_per_run", 0.0),
                "evacuees_total": summary["exits_used"].get(e.id, {}).get("total", 0),
                "blocked": e.id in v.blocked_exits,
                "role": e.role,
                "at": list(e.at),
            }
            for e in v.plan.exits
        },
        "hiding_places": {
            h.id: dict(summary.get("hiding_places", {}).get(h.id, {"sheltered": 0.0, "harmed": 0.0}))
            for h in v.plan.hiding_places
        },
        **({"storeys": by_storey(records)} if v.plan.levels else {}),
        "shooter_paths": paths,
        "harms": {"xy": hx, "t": ht, "run": hr},
        "heatmap": {
            "bin_m": HEATMAP_BIN_M,
            "origin": [extent[0], extent[2]],
            "density": dens.tolist(),
            "unit": "harmed per run per m2",
        },
    }


def variant_folders(names: Sequence[str]) -> dict[str, str]:
    """A folder name per variant under ``variants/``: lower case, ``-`` for anything else, unique."""
    out: dict[str, str] = {}
    for name in names:
        base = re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "variant"
        slug, i = base, 2
        while slug in out.values():
            slug, i = f"{base}-{i}", i + 1
        out[name] = slug
    return out


def write_layers(
    writer: LayerWriter | None,
    out_dir: Path,
    runs: Sequence[VariantRuns],
    summaries: Mapping[str, Mapping[str, Any]],
    layers: Mapping[str, str],
) -> list[Path]:
    """Each variant's layer at ``out_dir / layers[name]`` (nothing without a ``writer``)."""
    if writer is None:
        return []
    written = []
    for vr in runs:
        if vr.name not in layers:
            continue
        rel = Path(layers[vr.name])
        path = Path(out_dir) / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        back = Path(*[".."] * (len(rel.parts) - 1), "results.json")
        written.append(
            writer(path, vr.variant.plan, layer_data(vr, summaries[vr.name], results_json=str(back), seed=vr.seed))
        )
    return written
