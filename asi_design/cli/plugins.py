"""``asi-design plugins list|show``: what plugins are installed, what they provide, what broke."""

from __future__ import annotations

import argparse
import json
from typing import Any

from asi_design.cli._common import emit_json
from asi_design.core.errors import UnknownNameError
from asi_design.core.registry import suggest
from asi_design.core.version import __version__
from asi_design.elements.registry import ELEMENT_TYPES
from asi_design.io.registry import BUILTIN_SUFFIXES, LOADERS
from asi_design.plugins.manager import get_plugin_manager, plugin_infos
from asi_design.plugins.registry import PluginRegistry
from asi_design.runs.metrics import METRICS
from asi_design.shooters.registry import SHOOTERS

__all__ = ["register", "rows", "run_list", "run_show"]

_REGISTRIES: dict[str, PluginRegistry] = {
    "element": ELEMENT_TYPES,
    "loader": LOADERS,
    "metric": METRICS,
    "shooter": SHOOTERS,
}
_TYPES = tuple(_REGISTRIES)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "plugins",
        help="list installed plugins and what they provide",
        description="Design elements, layout loaders, metrics and shooter policies "
        "provided through the 'asi_design' entry-point group.",
    )
    sub = p.add_subparsers(dest="plugins_command", metavar="ACTION")
    ls = sub.add_parser("list", help="everything plugins provide, and plugins that failed to load")
    ls.add_argument("--type", choices=_TYPES, help="only this kind of thing")
    ls.set_defaults(func=run_list)
    show = sub.add_parser("show", help="describe one element type, loader, metric or shooter policy")
    show.add_argument("name", help="e.g. wing_wall")
    show.add_argument("--type", choices=_TYPES, help="when two kinds of thing share the name")
    show.set_defaults(func=run_show)
    p.set_defaults(func=run_list, type=None)  # bare "plugins" lists


def rows() -> list[dict[str, Any]]:
    """One row per provided thing, one per broken or disabled plugin, one per problem; built-ins first.

    Built-in: what asi-design registers itself (the YAML, USD and IFC loaders, the shooters
    ``random``, ``greedy``, ``ppo``, ``insider``, ``oracle`` and ``none``; ``plugin`` ``None``), then the first-party
    plugin's items. A plugin that loads but provides nothing (no hook implemented, or hooks that
    return no item) is a ``warning`` row saying so.
    """
    for registry in _REGISTRIES.values():
        len(registry)  # every stage asks its hook, so each plugin's provides and problems are complete
    own = {"plugin": None, "dist": "asi-design", "version": __version__, "status": "ok", "error": None}
    formats = dict.fromkeys(m.rsplit(".", 1)[-1].removesuffix("_plan") for m in BUILTIN_SUFFIXES.values())
    out = [{"name": name, "type": "loader", **own} for name in formats]  # read without importing them
    for kind, registry in _REGISTRIES.items():
        out += [
            {"name": name, "type": kind, **own} for name, _ in registry.in_order() if registry.provider(name) is None
        ]
    for info in plugin_infos():
        base = {"plugin": info.name, "dist": info.dist, "version": info.version}
        if info.status != "ok":
            out.append({"name": info.name, "type": "-", **base, "status": info.status, "error": info.error})
            continue
        for kind, name in info.provides:
            out.append({"name": name, "type": kind, **base, "status": "ok", "error": None})
        for problem in info.problems:
            out.append({"name": info.name, "type": "-", **base, "status": "problem", "error": problem})
        if not info.provides and not info.problems:
            out.append({"name": info.name, "type": "-", **base, "status": "warning", "error": _nothing(info)})
    return out


def _nothing(info) -> str:
    """Why a plugin that loaded lists nothing: which hooks its module implements, if any."""
    try:
        module = get_plugin_manager().get_plugin(info.name)
        hooks = sorted(c.name for c in get_plugin_manager().get_hookcallers(module) or ())
    except Exception:  # a listing never fails on the plugin it describes
        hooks = []
    what = (
        f"its hooks ({', '.join(hooks)}) return no item"
        if hooks
        else f"{info.value!r} implements no asi-design hook (asi_design.plugins.hookimpl)"
    )
    return f"provides nothing: {what}"


def run_list(args: argparse.Namespace) -> int:
    table = [r for r in rows() if not args.type or r["type"] in (args.type, "-")]
    if args.json:
        emit_json(args, table)
        return 0
    if args.quiet:  # names only, one per line
        print("\n".join(f"{r['type']} {r['name']}" for r in table))
        return 0
    head = ("NAME", "TYPE", "DISTRIBUTION", "VERSION", "STATUS")
    cells = [
        (r["name"], r["type"], r["dist"], r["version"], r["status"] + (f": {r['error']}" if r["error"] else ""))
        for r in table
    ]
    widths = [max(len(h), *(len(c[k]) for c in cells)) if cells else len(h) for k, h in enumerate(head)]
    if not cells:
        print(f"no {args.type or 'plugin'} provided by any plugin")
        return 0
    for line in [head] + cells:
        print("  ".join(v.ljust(w) for v, w in zip(line[:-1], widths)) + "  " + line[-1])
    broken = sum(r["status"] == "broken" for r in table)
    if broken:
        print(
            f"\n{broken} plugin{'s' if broken > 1 else ''} failed to load and {'were' if broken > 1 else 'was'} skipped."
        )
    return 0


def _describe(kind: str, name: str) -> dict[str, Any]:
    registry = _REGISTRIES[kind]
    info = registry.provider(name)
    d: dict[str, Any] = {
        "name": name,
        "type": kind,
        "plugin": info.name if info else None,
        "dist": info.dist if info else "asi-design",
        "version": info.version if info else None,
    }
    item = registry.get(name)
    if kind == "element":
        d.update(
            description=item.description,
            doc=(item.doc or "").strip(),
            blocks_shooter=item.blocks_shooter,
            blocks_occupants=item.blocks_occupants,
            blocks_sight=item.blocks_sight,
            params=[
                {
                    "name": p.name,
                    "type": p.type,
                    "default": None if p.required else p.default,
                    "required": p.required,
                    "range": p.range_text(),
                    "unit": p.unit,
                    "doc": p.doc,
                }
                for p in item.params
            ],
        )
    elif kind == "loader":
        d.update(
            description=item.description,
            suffixes=list(item.suffixes),
            writes=item.write is not None,
            options=list(item.options),
        )
    elif kind == "metric":
        d.update(description=item.description, unit=item.unit, label=item.title, compared=item.compare)
    else:
        d.update(description=((getattr(item, "__doc__", None) or "").strip().splitlines() or [""])[0])
    return d


def run_show(args: argparse.Namespace) -> int:
    kinds = [k for k in (args.type,) if k] or list(_TYPES)
    hits = [k for k in kinds if args.name in _REGISTRIES[k]]
    if not hits:
        known = sorted({n for k in kinds for n in _REGISTRIES[k]})
        raise UnknownNameError(
            f"no plugin provides {args.type or 'anything'} named {args.name!r}{suggest(args.name, known)}"
        )
    d = _describe(hits[0], args.name)
    if args.json:
        emit_json(args, d)
        return 0
    by = f"{d['plugin']} ({d['dist']} {d['version']})" if d["plugin"] else "asi-design (built in)"
    print(f"{d['name']}  [{d['type']}, from {by}]")
    print(f"  {d.get('description', '')}")
    if d.get("doc"):
        print("\n" + "\n".join("  " + ln if ln.strip() else "" for ln in d["doc"].splitlines()) + "\n")
    if d["type"] == "element":
        yes = lambda b: "yes" if b else "no"
        print(
            f"  blocks shooter: {yes(d['blocks_shooter'])}   blocks occupants: {yes(d['blocks_occupants'])}"
            f"   blocks sight: {yes(d['blocks_sight'])}"
        )
        print("  parameters:")
        for p in d["params"]:
            default = "required" if p["required"] else f"default {json.dumps(p['default'])}"
            unit = f" [{p['unit']}]" if p["unit"] else ""
            rng = f", {p['range']}" if p["range"] else ""
            print(f"    {p['name']:<13} {p['type'] + unit:<16} {default}{rng}")
            if p["doc"]:
                print(f"    {'':<13} {p['doc']}")
    elif d["type"] == "loader":
        print(f"  suffixes: {', '.join(d['suffixes'])}   writes: {'yes' if d['writes'] else 'no'}")
    elif d["type"] == "metric":
        print(
            f"  column: {d['name']}   unit: {d['unit'] or '-'}   compared in compare/batch: "
            f"{'yes' if d['compared'] else 'no'}"
        )
    if len(hits) > 1:
        print(f"  (also a {', '.join(hits[1:])} of that name: use --type)")
    return 0
