"""Report files: a batch's stored runs -> results.json, runs.csv, report.md, report.html and figures.

Everything here reads the :class:`~asi_design.runs.store.RunStore`, never the simulator, so a
report of a resumed or a cluster batch is the same as of one run in a single go: same rows,
same numbers, same bytes (results.json, runs.csv and report.md hold no timestamps or timings).
The numbers come from :mod:`asi_design.analysis.summary`, the document from
:mod:`asi_design.analysis.document`, the figures from :mod:`asi_design.drawing.figures`; a
comparison's report is :mod:`asi_design.analysis.comparison`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from asi_design.analysis.document import Doc
from asi_design.analysis.envelope import envelope, envelope_section
from asi_design.analysis.intervals import BOUNDS_NOTE
from asi_design.analysis.issues_box import issues_box, issues_json
from asi_design.analysis.layer import LayerWriter, write_layers
from asi_design.analysis.room_section import room_section
from asi_design.analysis.summary import (
    RATES,
    STOREY_OUTCOMES,
    VariantRuns,
    by_storey,
    extra_metrics,
    fmt_ci,
    fmt_pm,
    load_runs,
    metric_bounds,
    outcome_lines,
    summarise,
    summary_of,
)
from asi_design.analysis.trajectories import TRAJECTORY_FOLDER, export_variant
from asi_design.analysis.verdicts import resolution
from asi_design.core.canonical import canonical_json, config_hash
from asi_design.core.files import atomic_output
from asi_design.core.heap import quietly
from asi_design.core.version import __version__
from asi_design.drawing import figures as fg
from asi_design.drawing.replay import replay_scene
from asi_design.runs.catchment import Catchments, exit_catchments
from asi_design.runs.envelope import main_variants
from asi_design.runs.replays import with_replay_trajectories
from asi_design.runs.rooms import room_labels
from asi_design.runs.variant import Batch
from asi_design.sim.records import OUTCOMES

__all__ = [
    "RESULTS_FORMAT",
    "adapted_paragraph",
    "catchment_rows",
    "definitions",
    "ended_by",
    "episode_rules",
    "evaluate_report",
    "occupant_sentence",
    "outcome_rows",
    "replay_section",
    "setup_paragraph",
    "write_results",
]

RESULTS_FORMAT = 2  # 2: the four outcome states, per-run keys as seeds, paired comparisons


def write_results(
    out_dir: Path,
    batch: Batch,
    store,
    runs: Sequence[VariantRuns],
    extra: Mapping[str, Any],
    layers: Mapping[str, str] | None = None,
) -> Path:
    """results.json (seed, configuration, version, fingerprints, summaries, comparisons) and runs.csv.

    ``layers`` names each variant's results layer (relative to ``out_dir``), listed as its ``layer``.
    """
    info = store.batch() or {}
    data = {
        "asi_design": {"version": __version__, "results_format": RESULTS_FORMAT},
        "kind": batch.kind,
        "name": batch.name,
        "seed": batch.seed,
        "runs_per_variant": batch.runs,
        "design": "paired" if batch.paired else "independent",
        "outcomes": dict(OUTCOMES),
        "rate_unit": "percent of occupants",
        "command": info.get("command", ""),
        "config_hash": config_hash(batch.config()),
        "config": batch.config(),
        "variants": [
            {
                "name": vr.name,
                "seed": vr.seed,
                "plan": {
                    "name": vr.variant.plan.name,
                    "fingerprint": vr.variant.plan.fingerprint(),
                    "source": vr.variant.plan.source,
                },
                "blocked_exits": list(vr.variant.blocked_exits),
                "shooter": vr.variant.shooter,
                "preset": vr.variant.preset,
                "occupant_model": vr.variant.sim.occupant_model,
                **({"layer": layers[vr.name]} if layers and vr.name in layers else {}),
                **summarise(vr),
                **({"by_storey": by_storey(vr.records)} if vr.variant.plan.levels else {}),
            }
            for vr in runs
        ],
        **issues_json(batch),
        **extra,
    }
    out = Path(out_dir) / "results.json"
    with atomic_output(out) as tmp:
        tmp.write_text(
            json.dumps(json.loads(canonical_json(data)), indent=2, sort_keys=True, ensure_ascii=False) + "\n",
            encoding="utf-8",
        )
    store.to_csv(Path(out_dir) / "runs.csv")
    return out


def episode_rules(sim) -> str:
    """When the incident ends, in words (the preset's episode rules)."""
    ends = []
    if sim.response_time is not None:
        ends.append(f"armed responders arrive after {sim.response_time:g} s")
    ends.append(
        "no occupant is left in play (everyone evacuated, harmed or in a hiding place the shooter cannot enter)"
    )
    if sim.exterior_wall_ends:
        ends.append("the shooter touches an exterior wall")
    if sim.no_target_timeout is not None:
        ends.append(f"the shooter finds no new target for {sim.no_target_timeout:g} s")
    if sim.response_time is None:
        ends.append(f"{sim.time_cap:g} s pass")
    return "The incident ends when " + ", or when ".join(ends) + "."


def setup_paragraph(batch: Batch) -> str:
    v = batch.variants[0]
    changed = ", ".join(f"{k} = {val}" for k, val in v.overrides.items())
    sim = v.sim
    runs = (
        f"{batch.runs} runs per variant"
        if batch.precision is None
        else f"{batch.runs} runs per variant (precision mode)"
    )
    if len(batch.variants) > 1:
        shared = (
            "the same occupants (start points, speeds, reaction times), shooter spawn and policy draws "
            "wherever the geometry allows"
            if sim.common_draws
            else "the same random stream (the study's sequential draws: occupants coincide only where the "
            "variants' floor-cell lists agree)"
        )
        pairing = (
            f" Paired design: every variant ran with seed {batch.seed}, so run i of each variant had {shared}, "
            "and variants are compared run by run."
            if batch.paired
            else " Independent design: each variant's seed derives from its name, and variants are compared as "
            "independent groups."
        )
    else:
        pairing = ""
    return (
        f"{runs}, shooter `{v.shooter}`, preset `{v.preset}`"
        f"{' (' + changed + ')' if changed else ''}, seed {batch.seed}. {occupant_sentence(sim)} Harm within "
        f"{sim.harm_radius:g} m{' with line of sight' if sim.harm_needs_sight else ''}. {episode_rules(sim)} "
        "Rates are percent of all occupants; ± is one standard deviation over runs." + pairing
    )


def occupant_sentence(sim) -> str:
    """Which occupant model ran (``SimConfig.occupant_model``) and what it does, in words."""
    walk = f"{sim.occupant_speed:g} m/s (SD {sim.speed_sd:g})"
    if sim.occupant_model == "study":
        return (
            f"Occupant model: study (the reference study's): everyone freezes {sim.freeze_time:g} s, then walks "
            f"at {walk} to the nearest exit, entrance or hiding place, through doors of unlimited capacity."
        )
    parts = []
    if sim.density_speed:
        parts.append("walking speed falls with the crowd ahead (Weidmann's fundamental diagram)")
    if sim.door_flow is not None:
        parts.append(f"no door or exit passes more than {sim.door_flow:g} persons/s per metre of clear width")
    if sim.awareness:
        alarm = "no alarm" if sim.alarm_delay is None else f"the alarm {sim.alarm_delay:g} s after the first shot"
        parts.append(
            f"people respond to their first cue (the shooter in sight, a shot heard, {alarm}) after a "
            f"lognormal pre-movement time (median {sim.premove_threat:g} s after a threat, "
            f"{sim.premove_alarm:g} s after the alarm)"
        )
    else:
        parts.append(f"everyone freezes {sim.freeze_time:g} s")
    if sim.run_hide:
        parts.append(
            "they run for the nearest exit whose route keeps clear of where they saw or heard the shooter, else hide"
        )
    return f"Occupant model: {sim.occupant_model} (docs/occupants.md): walking at {walk}; " + "; ".join(parts) + "."


def adapted_paragraph(info: Mapping[str, Any] | None) -> str | None:
    """What the report says of a shooter ``--adapt`` fine-tuned on this site (``None``: none was)."""
    if not info:
        return None
    harm = (
        f"; harm rate in its training episodes {info['harm_rate_first']:.1f} % at the start, "
        f"{info['harm_rate_last']:.1f} % at the end"
        if info.get("harm_rate_first") is not None
        else ""
    )
    sps = info.get("steps_per_s")
    return (
        f"Shooter adapted to this site (`{info.get('name', 'ppo-adapted')}`, model in `{info.get('model')}`): "
        f"the `{info.get('base')}` model (fingerprint {info.get('base_fingerprint')}) fine-tuned with PPO for "
        f"{info.get('trained_steps', 0):,} steps ({info.get('steps', 0):,} asked) on {info.get('worlds')} "
        f"world{'s' * (info.get('worlds') != 1)} of this batch under its rules, seed {info.get('seed')}, critic "
        f"{info.get('critic')}, in {info.get('train_wall_s')} s"
        + (f" ({sps:,.0f} steps/s)" if sps else "")
        + harm
        + f". Weights SHA-256 {info.get('weights_sha256')}."
    )


def definitions(doc: Doc) -> None:
    """The four outcome states, one line each, and how the CIs are made."""
    doc.p(
        "Every occupant ends a run in exactly one state, so the four rates add up to 100 %: "
        + " ".join(outcome_lines())
        + " "
        + BOUNDS_NOTE
    )


def outcome_rows(s: Mapping[str, Any], extra: Sequence[Any] = ()) -> list[list[str]]:
    """Table rows: the four rates, the times, then plugin metrics (M ± SD, 95 % CI, range)."""
    m = s["metrics"]
    rows = [[f"{RATES[k]} (%)", fmt_pm(m[k]), fmt_ci(m[k]), f"{m[k]['min']:.1f}–{m[k]['max']:.1f}"] for k in RATES]
    for key, label, count in (
        ("time_to_first_harm", "time to first harm", "runs_with_harm"),
        ("evacuated_50_s", "50 % of evacuees out", "runs_with_evacuees"),
        ("evacuated_90_s", "90 % of evacuees out", "runs_with_evacuees"),
    ):
        t = s[key]
        if t[count]:
            rows.append([f"{label}, s ({t[count]} runs)", fmt_pm(t, 1), fmt_ci(t, 1), f"{t['min']:.1f}–{t['max']:.1f}"])
    d = s["duration_s"]
    rows.append(["incident length, s", fmt_pm(d, 1), fmt_ci(d, 1), f"{d['min']:.1f}–{d['max']:.1f}"])
    for x in extra:
        sm = m[x.name]
        rows.append([x.title, fmt_pm(sm), fmt_ci(sm), f"{sm['min']:.1f}–{sm['max']:.1f}"])
    return rows


def ended_by(s: Mapping[str, Any]) -> str:
    return ", ".join(f"{k.replace('_', ' ')} {n}" for k, n in s["end_reasons"].items())


def replay_section(doc: Doc, scene: dict, *, same_runs: bool = False) -> None:
    """ "Watch a run": the replay of a few runs (report.html only; report.md says where it is)."""
    doc.h("Watch a run")
    variants = list(scene["plans"])
    whys = list(dict.fromkeys(r["label"].split("(")[-1].split(":")[0] for r in scene["runs"]))
    picked = {
        "typical": "the typical run (harm count nearest the median)",
        "most harmed": "the run with the most harmed",
        "first": "the first run",
    }
    names = [picked.get(w, w) for w in whys]
    listed = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    if len(variants) == 1:
        which = f"Played back: {listed}."
    elif same_runs:
        which = (
            f"Played back for each of the {len(variants)} variants: the runs picked on the baseline ({listed}), "
            "at the same run indices in every variant; a paired comparison gives every variant the same incidents, so the menu "
            "switches designs for one incident."
        )
    else:
        which = f"Played back for each of the {len(variants)} variants: {listed} of that variant."
    occupants = all(r["occupants"] for r in scene["runs"])
    if occupants:
        which += (
            " Chosen over all the runs; their occupants are drawn whatever `--trajectories` says (the report "
            "simulates those runs again with every occupant recorded, and checks they are the stored runs)."
        )
    doc.p(
        which + " Drag the slider or press Play; the line is the shooter's path so far, each wine-red dot someone "
        "harmed there at that time"
        + (
            "; each occupant is a dot coloured by its state (waiting, walking, in a hiding place, harmed) "
            "until it leaves through an exit, where it is counted."
            if occupants
            else ". Occupants' own paths were not recorded for some of these runs, so they are not drawn there."
        )
        + (" Switch the design with the design menu." if len(variants) > 1 else "")
    )
    doc.replay(scene, "*An animated replay of these runs (shooter, harms, exits, time slider) is in report.html.*")


def catchment_rows(c: Catchments, exits_used: Mapping[str, Mapping[str, Any]]) -> list[list[str]]:
    """Table rows: exit, the rooms that drain to it, their floor (m2 and share), its measured use per run."""
    total_floor = sum(c.floor_m2.values()) or 1.0
    total_use = sum(exits_used.get(e, {}).get("mean_per_run", 0.0) for e in c.exits) or 1.0
    rows = []
    for e in c.exits:
        use = exits_used.get(e, {}).get("mean_per_run", 0.0)
        rows.append(
            [
                e,
                ", ".join(c.rooms[e]) or "none",
                f"{c.floor_m2[e]:.0f} ({100 * c.floor_m2[e] / total_floor:.0f} %)",
                f"{use:.2f} ({100 * use / total_use:.0f} %)",
            ]
        )
    return rows


def _catchment_section(doc: Doc, v, s: Mapping[str, Any]) -> None:
    c = exit_catchments(v)
    doc.h("Exit catchments")
    doc.figure(
        "exit_catchments",
        fg.exit_catchments(v.plan, c.image, c.extent, c.exits, blocked=v.blocked_exits, labels=room_labels(v)),
        "The building graph's rooms, corridor segments and doors, each coloured by the exit most of its floor "
        "is nearest to by walking distance (docs/occupants.md, the building graph), with the rooms' names as "
        "the tables give them (small rooms and crowded corridors unnamed).",
    )
    doc.table(
        ["exit", "rooms in its catchment", "their floor, m2 (share)", "evacuees per run (share)"],
        catchment_rows(c, s["exits_used"]),
    )
    doc.p(
        "A catchment is where occupants who walk straight out would go; the measured use differs where the "
        "shooter's position turns people to another exit or a hiding place, and where queues form."
    )


def incident_marks(sim, records) -> dict[str, float]:
    """The times the evacuation curve marks: the median first harm, the alarm after it, the responders."""
    firsts = sorted(r.time_to_first_harm for r in records if r.time_to_first_harm is not None)
    out: dict[str, float] = {}
    if firsts:
        first = float(firsts[len(firsts) // 2])
        out["first harm (median)"] = first
        if sim.alarm_delay is not None and sim.shooter_present:
            out[f"alarm (+{sim.alarm_delay:g} s)"] = first + float(sim.alarm_delay)
    if sim.response_time is not None and sim.response_time <= sim.time_cap:
        out["armed response"] = float(sim.response_time)
    return out


@quietly
def evaluate_report(
    batch: Batch,
    store,
    out_dir: Path,
    *,
    precision: Any = None,
    layer: LayerWriter | None = None,
    adapted: Mapping[str, Any] | None = None,
    env: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The report of one design: outcomes, times, trajectories, harm heat map, exit and hiding-place use,
    and with ``--shooters`` the design against each shooter (:mod:`asi_design.analysis.envelope`).

    With ``layer`` (:data:`~asi_design.analysis.layer.LayerWriter`, the command line passes the
    USD one), ``results.usda`` is written too, after the report. ``adapted`` (what ``--adapt``
    trained, as the command line records it) goes to results.json and under the set-up. ``env``:
    the batch's :func:`~asi_design.analysis.envelope.envelope` when the caller has it already
    (the command line prints it too); worked out here otherwise.
    """
    main = main_variants(batch)
    (vr,) = load_runs(main, store)
    vr, exported = export_variant(Path(out_dir) / TRAJECTORY_FOLDER, vr, store)
    v = vr.variant
    s = summarise(vr)
    env = envelope(batch, store) if env is None else env
    extra: dict[str, Any] = {"precision": precision.to_dict()} if precision is not None else {}
    extra["resolution"] = s["resolution"] = resolution(vr)
    if env is not None:
        extra["envelope"] = env
    if adapted:
        extra["adapted_shooter"] = dict(adapted)
    layers = {vr.name: "results.usda"} if layer is not None else None
    if exported is not None:
        extra["trajectories"] = {vr.name: f"{TRAJECTORY_FOLDER}/trajectories.json"}
    write_results(out_dir, batch, store, [vr], extra, layers)
    doc = Doc(title=f"{v.plan.name}: active-shooter evaluation")
    issues_box(doc, batch)
    doc.p(extra["resolution"]["sentence"])
    doc.p(setup_paragraph(main))
    if adapted:
        doc.p(adapted_paragraph(adapted))
    if precision is not None:
        doc.p(precision.sentence(comparison=False))
    doc.h("Outcomes")
    extra = extra_metrics([vr])
    doc.table(["metric", "M ± SD", "95 % CI", "range"], outcome_rows(s, extra))
    definitions(doc)
    if any(x.description for x in extra):
        doc.p(" ".join(f"{x.title[0].upper() + x.title[1:]}: {x.description}." for x in extra if x.description))
    doc.p(f"Episodes ended by: {ended_by(s)}.")
    if v.plan.levels:
        storeys = by_storey(vr.records)
        names = {lv.id: lv.name for lv in v.plan.levels}
        doc.h("Outcomes by storey")
        doc.p(
            "Each storey's occupants by where they started, as a share of that storey's people "
            f"(means over {len(vr.records)} runs)."
        )
        doc.table(
            ["storey", "occupants", "evacuated", "harmed", "sheltered", "in building"],
            [
                [names.get(k, k), f"{row['occupants']:g}"] + [f"{row[o]:.1f} %" for o in STOREY_OUTCOMES]
                for k, row in storeys.items()
            ],
        )
    envelope_section(doc, env)
    shown = with_replay_trajectories(batch, v.name, vr.records)  # its typical and worst runs with occupants
    replay_section(
        doc,
        replay_scene(
            [(v.name, v.plan, v.blocked_exits, shown)],
            runs=2,
            rooms={v.name: room_labels(v)},
            marks=incident_marks(v.sim, vr.records),
        ),
    )
    doc.h("Where the shooter went")
    doc.figure(
        "trajectories",
        fg.trajectories(v.plan, vr.records, blocked=v.blocked_exits),
        f"Shooter trajectories over {len(vr.records)} runs (each line one run).",
    )
    doc.h("Where people were harmed")
    doc.figure(
        "harm_heatmap",
        fg.harm_heatmap(v.plan, vr.records, blocked=v.blocked_exits),
        "Harmed occupants per run per square metre.",
    )
    doc.h("Evacuated over time")
    doc.figure(
        "evacuation_curve",
        fg.evacuation_curve(vr.records, marks=incident_marks(v.sim, vr.records)),
        f"Percent of occupants out over time ({v.sim.occupant_model} occupant model); a straight stretch is a "
        "queue at an exit's capacity. The dashed lines: the first harm (median over the runs), the alarm "
        "(that long after it) and the responders' arrival, which ends the incident: the plateau before it is "
        "the occupants who stay, hide or cannot get out.",
    )
    doc.h("Which exits people used")
    used = metric_bounds("exits_used", vr)  # evacuees through one exit: 0 to the occupants
    per_exit = {e.id: summary_of([m["exits_used"].get(e.id, 0) for m in vr.metrics], bounds=used) for e in v.plan.exits}
    doc.figure(
        "exit_usage",
        fg.exit_usage(per_exit, runs=vr.n, blocked=v.blocked_exits),
        "Evacuees per run through each exit (mean and 95 % CI).",
    )
    doc.table(
        ["exit", "evacuees per run", "total"],
        [[n, f"{u['mean_per_run']:.2f}", str(u["total"])] for n, u in s["exits_used"].items()],
    )
    _catchment_section(doc, v, s)
    room_section(doc, v, vr.records)
    if s["hiding_places"]:
        doc.h("Hiding places")
        doc.table(
            ["hiding place", "sheltered there, unharmed (per run)", "harmed there (per run)"],
            [[h, f"{o['sheltered']:.2f}", f"{o['harmed']:.2f}"] for h, o in s["hiding_places"].items()],
        )
    doc.h("Distribution over runs")
    rates = {RATES[k]: vr.pct(k) for k in RATES}
    doc.figure(
        "distributions",
        fg.rate_distributions(rates, {RATES[k]: summary_of(vr.pct(k), "rate") for k in RATES}),
        "Per-run rates; the line is the mean, the band its 95 % CI.",
    )
    doc.write(out_dir)
    write_layers(layer, out_dir, [vr], {vr.name: s}, layers or {})
    return s
