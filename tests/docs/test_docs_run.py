"""Every command and Python block of README.md and docs/*.md runs, as written (issue 26).

Which blocks run
----------------
- **Shell**: fenced blocks tagged ``sh``, ``bash``, ``shell`` or ``console``, and indented code
  blocks (four spaces, after a blank line) whose first line is a command: it starts with ``$ `` or
  with one of :data:`COMMAND_WORDS` (``asi-design``, ``python``, ``.venv/bin/...``, ``make``,
  ``dask``, ``pip``). Which lines are commands: where a block has lines starting with ``$ ``,
  those; otherwise in a fenced block every line, in an indented block every line that starts
  with a command word. Blank lines and ``#`` comments are skipped, a trailing ``\\`` joins the next
  line, and every other line is output the document shows. A command whose shown output has a
  line ``asi-design: error: ...`` must fail with that line on stderr (``...`` stands for
  anything); every other command must exit 0. Other output lines are not compared: at the
  smoke-test size (below) the numbers differ from the documented ones.
- **Python**: fenced ``python`` blocks, executed in order in one namespace per document (a later
  block sees what an earlier one defined), in the document's folder.
- **Nothing else runs**: ``yaml``, ``toml``, ``json``, ``text`` and untagged fences, indented output
  and formulas. Any block becomes a file the commands after it read with the ``file`` marker.
- Checked, not run: ``make TARGET`` (``make test`` is this suite; ``make evaluate`` sets up
  ``.venv``): the Makefile must have the target; a benchmark, ``[python] benchmarks/NAME.py ...``
  (minutes of full-size runs, which the smoke-test size does not reach): the script must exist
  and define every ``--option`` the command gives.

Markers: an HTML comment on the last non-blank line before the block
----------------------------------------------------------------------
- ``<!-- excerpt -->``: part of a larger program, file or output, not meant to run alone (an
  optional reason after a colon: ``<!-- excerpt: the hook of a plugin module -->``).
- ``<!-- placeholder -->``: names what the reader brings (``building.ifc``, a cluster's address).
- ``<!-- file: PATH -->``: the block's text is written to ``PATH`` in the document's folder, for
  the commands after it (a plan shown in full, then validated).

A misspelt marker is no marker: the block then runs (and fails where it cannot).

How
---
Each document runs in its own temporary folder holding copies of ``layouts/`` and ``examples/``
(links to ``plugins/``, ``benchmarks/`` and ``.venv``; a sibling ``shared`` links to
``../shared`` where that exists, so the public IFC samples are ``../shared/data/ifc/...``), with
``ASI_DESIGN_SMOKE=1``: at most 4 runs per variant and for ``--max-runs``, 2,048 training steps,
4 training layouts, 16 training environments, the runs in-process and 60 s incidents
(``asi_design.core.defaults.SMOKE``; docs/usage.md, "Smoke-test size"). A plain ``asi-design ...``
command runs in-process through :func:`asi_design.cli.main` (as the CLI tests do: no interpreter
start, kernels and the world cache warm); one with shell syntax runs in ``bash`` with
``.venv/bin`` first on ``PATH``. README.md repeats commands of the docs: a command already run
in another document, on the same inputs, into a folder that did not exist, has its output and
files copied rather than simulated again. A block that reads the public IFC samples
(``shared/data/ifc``) is skipped, saying so, where they are absent; so is one needing
ifcopenshell without it. Each document's line in the output (``pytest -s``) gives every block's
time and what was not run.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
COMMAND_WORDS = ("asi-design", "python", "python3", ".venv/bin/", "make", "dask", "pip")
SHELL_TAGS = ("sh", "bash", "shell", "console")
IFC_SAMPLES = ROOT.parent / "shared" / "data" / "ifc"
_SHELL_SYNTAX = re.compile(r"[|&;<>`]|\$\(")
_MARKER = re.compile(r"^\s*<!--\s*(excerpt|placeholder|file)\s*(?::\s*(.*?))?\s*-->\s*$")


@dataclass
class Command:
    """One command of a shell block: its line in the document, the text, the errors it shows."""

    line: int
    text: str
    errors: list[str] = field(default_factory=list)


@dataclass
class Block:
    """A code block of a document: where it starts, what it is, its text and its marker."""

    doc: Path
    line: int
    kind: str  # "shell", "python", "text"
    text: str
    marker: str | None = None
    argument: str = ""
    commands: list[Command] = field(default_factory=list)

    @property
    def where(self) -> str:
        return f"{self.doc.name}:{self.line}"


def _is_command(line: str) -> bool:
    s = line.strip()
    return s.startswith("$ ") or any(s == w or s.startswith(w if w.endswith("/") else w + " ") for w in COMMAND_WORDS)


def _commands(text: str, first_line: int, *, fenced: bool) -> list[Command]:
    """The commands of a shell block, each with the error lines its shown output has.

    With ``$ `` prompts, the prompted lines are the commands; else in a fenced block every line
    is one, in an indented block every line that starts with a command word. The rest is output.
    """
    lines = text.split("\n")
    prompted = any(ln.startswith("$ ") for ln in lines)
    out: list[Command] = []
    i = 0
    while i < len(lines):
        ln = lines[i]
        start = i
        s = ln.removeprefix("$ ").strip()
        output = not ln.startswith("$ ") if prompted else s.startswith("asi-design:") or not (fenced or _is_command(s))
        if output:
            if out and s.startswith("asi-design: error:"):  # an error shown under the command
                out[-1].errors.append(s.removeprefix("asi-design: error:").strip())
            i += 1
            continue
        if not s or s.startswith("#"):
            i += 1
            continue
        while s.endswith("\\") and i + 1 < len(lines):
            i += 1
            s = s[:-1].rstrip() + " " + lines[i].strip()
        out.append(Command(line=first_line + start, text=s))
        i += 1
    return out


def parse_blocks(path: Path, text: str | None = None) -> list[Block]:
    """Every code block of a Markdown document, classified by the rules above."""
    lines = (path.read_text(encoding="utf-8") if text is None else text).split("\n")
    blocks: list[Block] = []

    def marker_before(i: int) -> tuple[str | None, str]:
        j = i - 1
        while j >= 0 and not lines[j].strip():
            j -= 1
        m = _MARKER.match(lines[j]) if j >= 0 else None
        return (m.group(1), m.group(2) or "") if m else (None, "")

    i = 0
    while i < len(lines):
        ln = lines[i]
        fence = re.match(r"^(\s{0,3})(```+)\s*([\w-]*)", ln)
        if fence:
            indent, ticks, tag = fence.group(1), fence.group(2), fence.group(3).lower()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith(ticks):
                j += 1
            body = "\n".join(x[len(indent) :] if x.startswith(indent) else x for x in lines[i + 1 : j])
            kind = "shell" if tag in SHELL_TAGS else "python" if tag == "python" else "text"
            marker, arg = marker_before(i)
            b = Block(path, i + 1, kind, body, marker, arg)
            if kind == "shell":
                b.commands = _commands(body, i + 2, fenced=True)
            blocks.append(b)
            i = j + 1
            continue
        if ln.startswith("    ") and ln.strip() and (i == 0 or not lines[i - 1].strip()):
            j = i
            while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
                j += 1
            while j > i and not lines[j - 1].strip():
                j -= 1
            body = "\n".join(x[4:] for x in lines[i:j])
            marker, arg = marker_before(i)
            if _is_command(lines[i]):
                b = Block(path, i + 1, "shell", body, marker, arg)
                b.commands = _commands(body, i + 1, fenced=False)
            else:
                b = Block(path, i + 1, "text", body, marker, arg)
            blocks.append(b)
            i = j
            continue
        i += 1
    return blocks


# ----------------------------------------------------------------------------- running
def _folder(tmp: Path) -> Path:
    """The document's folder: copies of layouts/ and examples/, links to what commands only read."""
    work = tmp / "main"
    work.mkdir()
    for name in ("layouts", "examples"):
        shutil.copytree(ROOT / name, work / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "build"))
    for name in ("plugins", "benchmarks", ".venv", "tests"):  # tests/: the kept models a page names
        if (ROOT / name).exists():
            (work / name).symlink_to(ROOT / name)
    if (ROOT.parent / "shared").is_dir():
        (tmp / "shared").symlink_to(ROOT.parent / "shared")
    return work


def _skip_reason(block: Block) -> str | None:
    """Why a block cannot run on this machine (the IFC samples or ifcopenshell missing), or ``None``."""
    if "shared/data/ifc" in block.text and not IFC_SAMPLES.is_dir():
        return f"the public IFC samples ({IFC_SAMPLES}) are absent"
    if ".ifc" in block.text:
        try:
            import ifcopenshell  # noqa: F401
        except ImportError:
            return "ifcopenshell (the [ifc] extra) is not installed"
    return None


_CACHE: dict[tuple, tuple[int, str, str, Path, dict[str, tuple[int, int]]]] = {}


def _stat(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except FileNotFoundError:
        return None
    return st.st_size, st.st_mtime_ns


def _listing(work: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``work`` (links not followed) with its size and modification time."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(work):
        dirnames[:] = [d for d in dirnames if not (Path(dirpath) / d).is_symlink()]
        for f in filenames:
            path = Path(dirpath) / f
            stat = None if path.is_symlink() else _stat(path)
            if stat is not None:
                out[str(path.relative_to(work))] = stat
    return out


def _digest(work: Path, argv: list[str], shipped: list[str]) -> str:
    """What a command can read: the copied layouts/ and examples/ files (as they are now in
    ``work``) and every path ``argv`` names (a file a block wrote, a model folder a command made)."""
    h = hashlib.sha256()
    named = [a for a in argv if not a.startswith("-") and (work / a).exists()]
    for rel in [*shipped, *named]:
        path = work / rel
        files = sorted(path.rglob("*")) if path.is_dir() else [path]
        for f in files:
            if f.is_file():
                h.update(f"{f.relative_to(work)}\n".encode() + hashlib.sha256(f.read_bytes()).digest())
            elif not f.exists():
                h.update(f"{rel}: -\n".encode())
    return h.hexdigest()


def _torch_threads() -> int | None:
    torch = sys.modules.get("torch")
    return None if torch is None else int(torch.get_num_threads())


def _matches(expected: str, actual: str) -> bool:
    pattern = ".*?".join(re.escape(part.strip()) for part in expected.split("..."))
    return re.search(pattern, actual) is not None


class _Runner:
    """Runs one document's blocks in its folder, timing each."""

    def __init__(self, doc: Path, work: Path, monkeypatch: pytest.MonkeyPatch) -> None:
        self.doc, self.work, self.mp = doc, work, monkeypatch
        self.namespace: dict[str, object] = {"__name__": f"docs_{doc.stem}"}
        self.times: list[tuple[str, float]] = []
        self.skipped: list[str] = []
        self.reused = 0
        self.shipped = sorted(_listing(work))  # the copies of layouts/ and examples/
        self.env = {
            **os.environ,
            "ASI_DESIGN_SMOKE": "1",
            "PATH": f"{ROOT / '.venv' / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}",
            "MPLBACKEND": "Agg",
        }

    def command(self, block: Block, cmd: Command) -> None:
        where = f"{block.doc.name}:{cmd.line}: {cmd.text}"
        words = shlex.split(cmd.text, comments=True)
        if words[0] == "make":
            makefile = (ROOT / "Makefile").read_text()
            for target in words[1:]:
                assert re.search(rf"^{re.escape(target)}:", makefile, re.M), f"{where}: no target {target!r}"
            return
        script = next((w for w in words[:2] if w.startswith("benchmarks/") and w.endswith(".py")), None)
        if script is not None:
            source = (ROOT / script).read_text(encoding="utf-8")
            for option in (w.split("=")[0] for w in words if w.startswith("--")):
                assert f'"{option}"' in source, f"{where}: {script} has no option {option}"
            return
        t0 = time.perf_counter()
        if words[0] == "asi-design" and not any(_SHELL_SYNTAX.search(w) for w in words):  # comments left out
            code, out, err = self._cached(words[1:])
        else:
            done = subprocess.run(
                ["bash", "-c", cmd.text],
                cwd=self.work,
                env=self.env,
                capture_output=True,
                text=True,
                timeout=300,
            )
            code, out, err = done.returncode, done.stdout, done.stderr
        self.times.append((where, time.perf_counter() - t0))
        shown = f"\n--- exit {code}\n--- stdout\n{out[-3000:]}\n--- stderr\n{err[-3000:]}"
        if cmd.errors:
            assert code != 0, f"{where}: the document shows an error, the command succeeded{shown}"
            for e in cmd.errors:
                assert _matches(e, err), f"{where}: the error shown is not the one printed: {e!r}{shown}"
        else:
            assert code == 0, f"{where}: failed{shown}"

    def _cached(self, argv: list[str]) -> tuple[int, str, str]:
        """:meth:`_in_process`, or what the same command did in another document's folder.

        README.md and the docs repeat commands. Where the command line and what it reads
        (``layouts/``, ``examples/``, every path it names) are the same, the first run wrote
        only new files, and none of them exists here yet, its output and files are copied
        instead of simulating again.
        """
        key = (tuple(argv), _digest(self.work, argv, self.shipped))
        hit = _CACHE.get(key)
        if (
            hit is not None
            and not any((self.work / rel).exists() for rel in hit[4])
            and all(_stat(hit[3] / rel) == stat for rel, stat in hit[4].items())  # not changed since
        ):
            code, out, err, source, files = hit
            for rel in files:
                target = self.work / rel
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source / rel, target)
            self.reused += 1
            return code, out, err
        before = _listing(self.work)
        code, out, err = self._in_process(argv)
        after = _listing(self.work)
        files = {rel: stat for rel, stat in after.items() if before.get(rel) != stat}
        if not any(rel in before for rel in files):  # the first folder stays until the session ends
            _CACHE[key] = (code, out, err, self.work, files)
        return code, out, err

    def _in_process(self, argv: list[str]) -> tuple[int, str, str]:
        import numba

        from asi_design.cli import main

        out, err = io.StringIO(), io.StringIO()
        threads = numba.get_num_threads(), _torch_threads()
        with self.mp.context() as mp:
            mp.chdir(self.work)
            mp.setenv("ASI_DESIGN_SMOKE", "1")
            mp.setattr(sys, "argv", ["asi-design", *argv])
            try:
                with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                    code = main(argv)
            finally:  # `--jobs 1` of train and simulate sets them for the process: not for the next command
                numba.set_num_threads(threads[0])
                if threads[1] is not None:
                    sys.modules["torch"].set_num_threads(threads[1])
        return code, out.getvalue(), err.getvalue()

    def python(self, block: Block) -> None:
        t0 = time.perf_counter()
        out = io.StringIO()
        with self.mp.context() as mp:
            mp.chdir(self.work)
            mp.setenv("ASI_DESIGN_SMOKE", "1")
            with contextlib.redirect_stdout(out):
                exec(compile(block.text, f"{block.doc}:{block.line}", "exec"), self.namespace)
        self.times.append((f"{block.where}: python", time.perf_counter() - t0))

    def run(self, blocks: list[Block]) -> None:
        for b in blocks:
            if b.marker in ("excerpt", "placeholder"):
                self.skipped.append(f"{b.where}: {b.marker}" + (f" ({b.argument})" if b.argument else ""))
                continue
            if b.marker == "file":
                assert b.argument, f"{b.where}: <!-- file: PATH --> needs a path"
                target = self.work / b.argument
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(b.text + "\n", encoding="utf-8")
                continue
            if b.kind == "text":
                continue
            reason = _skip_reason(b)
            if reason is not None:
                self.skipped.append(f"{b.where}: skipped, {reason}")
                continue
            if b.kind == "python":
                self.python(b)
            else:
                for c in b.commands:
                    self.command(b, c)


# Run in tests/docs/test_docs_run_more.py instead: a test file stays on one pytest-xdist worker,
# and these documents take about as long as all the others, so the two files share the workers.
# A command is reused only from a document run before it in the same process (_CACHE): README.md
# (first here) shares six simulating commands with usage.md and one each with search.md and
# reproduction.md, so those stay in this file; of the four below only shooter.md and plugins.md
# share anything with README.md, cheap commands (export-model, plugins list/show).
SECOND = ("envelope.md", "ifc.md", "plugins.md", "shooter.md")
FIRST = [d for d in DOCS if d.name not in SECOND]


@pytest.mark.parametrize("doc", FIRST, ids=[d.name for d in FIRST])
def test_document_runs(doc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run_document(doc, tmp_path, monkeypatch)


def run_document(doc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every block of ``doc`` in a fresh folder (see the module docstring), skipping as it says."""
    blocks = parse_blocks(doc)
    runner = _Runner(doc, _folder(tmp_path), monkeypatch)
    try:
        runner.run(blocks)
    finally:
        timing = ", ".join(f"{w.split(': ', 1)[0]} {s:.1f} s" for w, s in runner.times)
        print(f"{doc.name}: {timing}" + (f" ({runner.reused} reused from another document)" if runner.reused else ""))
        for line in runner.skipped:
            print(f"  not run: {line}")
    if any("skipped," in s for s in runner.skipped):
        pytest.skip("; ".join(s for s in runner.skipped if "skipped," in s))


# ----------------------------------------------------------------------------- the rules
def test_rules_pick_the_blocks(tmp_path: Path) -> None:
    text = "\n".join(
        [
            "Intro.",
            "",
            "```sh",
            "asi-design validate layouts/office.usda   # checks",
            "make test",
            "```",
            "",
            "    $ asi-design evaluate plan.yaml",
            "    ...",
            "    asi-design: error: plan.yaml: elements[0].kind: unknown ...",
            "",
            "Text.",
            "",
            "    asi-design: error: an error shown alone is output, not a command",
            "",
            "<!-- excerpt: part of a plugin -->",
            "```python",
            "def f(): ...",
            "```",
            "<!-- file: plan.yaml -->",
            "```yaml",
            "asi_layout: 1",
            "```",
            "",
            "<!-- placeholder -->",
            "",
            "    asi-design validate building.ifc \\",
            "        --storey 'Level 1'",
            "",
            "A formula:",
            "",
            "    v = v0 * max(a, b)",
            "",
            "A command and what it prints:",
            "",
            "    asi-design compare a.yaml b.yaml --runs 100",
            "",
            "    office vs office_wing_walls: 100 runs per variant, seed 0, paired",
            "    ...",
        ]
    )
    blocks = parse_blocks(tmp_path / "x.md", text)
    assert [(b.line, b.kind, b.marker) for b in blocks] == [
        (3, "shell", None),
        (8, "shell", None),
        (14, "text", None),
        (17, "python", "excerpt"),
        (21, "text", "file"),
        (27, "shell", "placeholder"),
        (32, "text", None),
        (36, "shell", None),
    ]
    assert [c.text for c in blocks[0].commands] == ["asi-design validate layouts/office.usda   # checks", "make test"]
    (cmd,) = blocks[1].commands
    assert cmd.text == "asi-design evaluate plan.yaml" and cmd.errors == ["plan.yaml: elements[0].kind: unknown ..."]
    assert blocks[3].argument == "part of a plugin" and blocks[4].argument == "plan.yaml"
    assert [c.text for c in blocks[5].commands] == ["asi-design validate building.ifc --storey 'Level 1'"]
    assert [c.text for c in blocks[7].commands] == ["asi-design compare a.yaml b.yaml --runs 100"]
    assert _matches(
        "plan.yaml: elements[0].kind: unknown ...", "asi-design: error: plan.yaml: elements[0].kind: unknown x"
    )


def test_every_document_is_collected() -> None:
    assert ROOT / "README.md" in DOCS and ROOT / "docs" / "usage.md" in DOCS
    assert len(DOCS) == 1 + len(list((ROOT / "docs").glob("*.md")))
    assert all((ROOT / "docs" / name) in DOCS for name in SECOND)  # each runs in one of the two files


def _options_of(command: str) -> set[str]:
    """Every ``--option`` the parser of ``command`` (``study exits`` included) accepts."""
    import argparse

    from asi_design.cli import build_parser

    parser = build_parser(command.split()[0])
    for word in command.split():
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = sub.choices[word]
    return {o for a in parser._actions for o in a.option_strings if o.startswith("--")}


def test_usage_options_table_names_the_commands_that_take_each() -> None:
    """docs/usage.md's options table: each option is taken by exactly the commands its row names."""
    text = (ROOT / "docs" / "usage.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| (`--.*?) \| ([a-z, ]+) \| .* \|$", text, re.M)
    assert len(rows) >= 20, "the options table moved or changed shape"
    commands = {"evaluate": "evaluate", "compare": "compare", "batch": "batch", "study": "study exits"}
    options = {name: _options_of(cmd) for name, cmd in commands.items()}
    for cell, names in rows:
        listed = {n.strip() for n in names.split(",")}
        assert listed <= set(commands), (cell, names)
        for option in re.findall(r"`(--[a-z-]+)", cell):
            have = {name for name, opts in options.items() if option in opts}
            assert have == listed, f"{option}: the table says {sorted(listed)}, the parsers {sorted(have)}"
