"""``Doc``: a report as blocks (headings, paragraphs, tables, figures), rendered twice.

Markdown with figures as PNG files under ``figures/``, and one self-contained HTML file with the
same PNGs embedded as base64 and the replay (:mod:`asi_design.drawing.replay`) as inline SVG and
script, so it can be mailed or archived without its folder. Its Content-Security-Policy lets the
page load nothing from anywhere (images only as ``data:``), so a browser proves it needs nothing
else. The blocks hold no timestamps or timings, so the same numbers give the same bytes.
"""

from __future__ import annotations

import base64
import functools
import html
import re
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from asi_design.core.files import atomic_output
from asi_design.drawing.figures import PAGE_PX, encode_png
from asi_design.drawing.fit import render_for_page
from asi_design.drawing.replay import REPLAY_CSS, replay_html

__all__ = ["Doc", "text_table"]


def text_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A plain aligned table for the terminal."""
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) if rows else len(str(h)) for i, h in enumerate(headers)]
    line = lambda cells: "  ".join(
        str(c).ljust(w) if i == 0 else str(c).rjust(w) for i, (c, w) in enumerate(zip(cells, widths))
    )
    return "\n".join([line(headers), "  ".join("-" * w for w in widths), *(line(r) for r in rows)])


@dataclass
class Doc:
    """A report as blocks, rendered to Markdown (figures as files) and self-contained HTML."""

    title: str
    blocks: list[tuple] = field(default_factory=list)

    def h(self, text: str, level: int = 2) -> None:
        self.blocks.append(("h", level, text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def box(self, title: str, lines: Sequence[str], *, kind: str = "note") -> None:
        """A framed block (``kind`` ``error`` or ``note``): a title and one line per item."""
        self.blocks.append(("box", kind, title, [str(x) for x in lines]))

    def table(self, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
        self.blocks.append(("table", list(headers), [[str(c) for c in r] for r in rows]))

    def figure(self, name: str, fig, caption: str) -> None:
        """Draw ``fig`` now, fitted to the page (:func:`~asi_design.drawing.fit.render_for_page`); its
        PNG is compressed on a background thread while the report goes on."""
        r = render_for_page(fig)
        fit = {"text_px": r.min_text_px, "clipped": r.clipped}
        self.blocks.append(("figure", name, _encoder().submit(encode_png, r.pixels), caption, fit))

    def _settled(self) -> list[tuple]:
        """The blocks with every figure's PNG bytes in place (waiting for those still being compressed)."""
        self.blocks = [
            (b[0], b[1], b[2].result(), *b[3:]) if b[0] == "figure" and isinstance(b[2], Future) else b
            for b in self.blocks
        ]
        return self.blocks

    def replay(self, scene: dict, note: str) -> None:
        """The animated replay of ``scene`` (:func:`~asi_design.drawing.replay.replay_scene`); Markdown gets ``note``."""
        self.blocks.append(("replay", scene, note))

    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self._settled():
            if b[0] == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "table":
                out.append("| " + " | ".join(_md(c) for c in b[1]) + " |")
                out.append("|" + "|".join("---" if i == 0 else "---:" for i in range(len(b[1]))) + "|")
                out += ["| " + " | ".join(_md(c) for c in r) + " |" for r in b[2]]
                out.append("")
            elif b[0] == "figure":
                out += [f"![{b[3]}](figures/{b[1]}.png)", "", f"*{b[3]}*", ""]
            elif b[0] == "box":
                out += [f"> **{b[2]}**", ">"] + [f"> - {x}" for x in b[3]] + [""]
            elif b[0] == "replay":
                out += [b[2], ""]
        return "\n".join(out).rstrip() + "\n"

    def html(self) -> str:
        parts = [
            f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><meta http-equiv='Content-Security-Policy' "
            f'content="{_CSP}"><title>{html.escape(self.title)}'
            f"</title><style>{_CSS}{REPLAY_CSS}</style></head><body><main>",
            f"<h1>{html.escape(self.title)}</h1>",
        ]
        for b in self._settled():
            if b[0] == "h":
                parts.append(f"<h{b[1]}>{html.escape(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                parts.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "table":
                head = "".join(f"<th>{html.escape(c)}</th>" for c in b[1])
                body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in b[2])
                parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            elif b[0] == "figure":
                data = base64.b64encode(b[2]).decode("ascii")
                fit = b[4] if len(b) > 4 else {"text_px": float("nan"), "clipped": ()}
                checks = (
                    f" data-name='{html.escape(b[1], quote=True)}' data-text-px='{fit['text_px']:.1f}'"
                    f" data-clipped='{html.escape(' | '.join(fit['clipped']), quote=True)}'"
                )
                parts.append(
                    f"<figure><img{checks} alt='{html.escape(b[3], quote=True)}' src='data:image/png;base64,{data}'>"
                    f"<figcaption>{html.escape(b[3])}</figcaption></figure>"
                )
            elif b[0] == "box":
                items = "".join(f"<li>{_inline(x)}</li>" for x in b[3])
                parts.append(
                    f"<aside class='box {b[1]}'><p><strong>{_inline(b[2])}</strong></p><ul>{items}</ul></aside>"
                )
            elif b[0] == "replay":
                parts.append(replay_html(b[1]))
        parts.append("</main></body></html>\n")
        return "\n".join(parts)

    def write(self, out_dir: Path) -> list[Path]:
        """Write report.md, report.html and figures/NAME.png; each file appears only when complete."""
        out_dir = Path(out_dir)
        figdir = out_dir / "figures"
        figdir.mkdir(parents=True, exist_ok=True)
        written = []
        for b in self._settled():
            if b[0] == "figure":
                with atomic_output(figdir / f"{b[1]}.png") as tmp:
                    tmp.write_bytes(b[2])
                written.append(figdir / f"{b[1]}.png")
        for name, text in (("report.md", self.markdown()), ("report.html", self.html())):
            with atomic_output(out_dir / name) as tmp:
                tmp.write_text(text, encoding="utf-8")
            written.append(out_dir / name)
        return written


@functools.cache
def _encoder() -> ThreadPoolExecutor:
    """One thread for PNG compression: PIL releases the GIL there, so it overlaps the next figure's drawing."""
    return ThreadPoolExecutor(max_workers=1, thread_name_prefix="asi-design-png")


_CSP = "default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'"
"""Nothing but what the page holds: inline style and script, images as data: URLs."""

_CSS = (
    "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;color:#222;background:#fafafa;margin:0}"
    f"main{{max-width:{PAGE_PX}px;margin:0 auto;padding:1.5rem 2rem;background:#fff}}"
    "h1{font-size:1.6rem;margin-top:0}h2{font-size:1.25rem;border-bottom:1px solid #ddd;padding-bottom:.2rem;"
    "margin-top:2rem}table{border-collapse:collapse;margin:.8rem 0;font-size:.88rem}"
    "th,td{border:1px solid #ddd;padding:.3rem .6rem;text-align:right}th:first-child,td:first-child"
    "{text-align:left}thead{background:#f0f0f0}figure{margin:1rem 0}img{max-width:100%;height:auto}"
    "figcaption{font-size:.85rem;color:#555;font-style:italic}code{background:#f3f3f3;padding:0 .2rem}"
    ".box{border:2px solid #888;border-radius:4px;padding:.2rem 1rem;margin:1rem 0;background:#f7f7f7}"
    ".box.error{border-color:#c0392b;background:#fdecea}.box ul{margin:.3rem 0 .6rem}"
)


def _md(c: str) -> str:
    return str(c).replace("|", "\\|")


def _inline(text: str) -> str:
    """Markdown-ish inline text to HTML: ``code`` and **bold**, everything else escaped."""
    t = html.escape(text)
    t = re.sub(r"`([^`]+)`", r"<code>\1</code>", t)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", t)
