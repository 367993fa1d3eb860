"""Diagnostic codes: one registry, one table in the docs, every finding built from a defined code.

A code is a promise to scripts (``validate --json``, ``results.json``): the table in
docs/usage.md must list exactly the registry's codes with their level, fatality and meaning,
every ``issue("...")`` in the source must name a defined code, and the gate decides what is
fatal by code, not by the wording of a message.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from asi_design.core.diagnostics import CODES, Code, Issue, define_code, issue

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "asi_design").rglob("*.py")) + sorted((ROOT / "plugins").rglob("*.py"))
_ROW = re.compile(r"^\| `([A-Z]\d{3})` \| (error|warning) \| (yes|no) \| (.+) \|$")


def _docs_table() -> list[tuple[str, str, bool, str]]:
    text = (ROOT / "docs" / "usage.md").read_text(encoding="utf-8")
    section = text.split("\n## Diagnostic codes\n", 1)[1].split("\n## ", 1)[0]
    rows = [m.groups() for line in section.splitlines() if (m := _ROW.match(line))]
    return [(code, level, fatal == "yes", meaning) for code, level, fatal, meaning in rows]


def _defined_in_source() -> list[str]:
    return [
        code
        for path in SOURCES
        for code in re.findall(
            r"""^define_code\(\s*["']([A-Z]\d{3})["']""", path.read_text(encoding="utf-8"), flags=re.M
        )
    ]


def test_the_docs_table_lists_exactly_the_registered_codes():
    # the built-in codes: a third-party plugin installed in this venv (the example bollards
    # plugin, which another test installs) may have registered X codes of its own by now
    builtin = set(_defined_in_source())
    registered = [(c.code, c.level, c.fatal, c.summary) for c in CODES.values() if c.code in builtin]
    table = _docs_table()
    assert len(table) == len({row[0] for row in table}), "a code is listed twice in docs/usage.md"
    assert sorted(table) == sorted(registered)


def test_every_code_the_source_names_is_defined_and_each_built_in_once():
    used, defined = set(), []
    for path in SOURCES:
        text = path.read_text(encoding="utf-8")
        used |= set(re.findall(r"""\b(?:issue|_found)\(\s*["']([A-Z]\d{3})["']""", text))
        defined += re.findall(r"""^define_code\(\s*["']([A-Z]\d{3})["']""", text, flags=re.M)
    assert used, "no issue(...) call found: the pattern is stale"
    assert used - set(CODES) == set()
    assert sorted(defined) == sorted(set(defined)), "a code is defined twice"
    assert set(defined) <= set(CODES)
    assert all(c.startswith("X") for c in set(CODES) - set(defined)), "only plugins add codes, and only X codes"
    # every stage builds its findings from codes
    assert {c[0] for c in used} == {"F", "P", "D", "W"}


def test_levels_and_fatality_come_from_the_code():
    assert issue("W302", "walls", "m").level == "error" and not issue("W302", "walls", "m").fatal
    assert issue("W101", "shooter_spawn", "m").fatal and issue("P150", "exits[1].id", "m").fatal
    assert issue("W301", "walls", "m").level == "warning" and not issue("W301", "walls", "m").fatal
    with pytest.raises(ValueError, match="unknown diagnostic code 'W399'"):
        issue("W399", "walls", "m")
    with pytest.raises(ValueError, match="contradicts code W302"):
        Issue(level="warning", where="walls", message="m", code="W302")


def test_a_plugins_issue_without_a_code_gets_x100_or_x200():
    err, warn = (Issue(level=lv, where="exits[1]", message="m") for lv in ("error", "warning"))
    assert (err.code, warn.code) == ("X100", "X200")
    assert not err.fatal  # a plugin's complaint does not stop --force; the simulator can run the plan
    assert err.to_dict() == {"level": "error", "code": "X100", "where": "exits[1]", "message": "m", "at": None}
    assert str(warn) == "warning: exits[1]: m"


def test_define_code_refuses_a_changed_meaning_and_malformed_codes():
    try:
        assert define_code("X901", "warning", "a test code") == define_code("X901", "warning", "a test code")
        with pytest.raises(ValueError, match="already defined"):
            define_code("X901", "error", "a test code")
        assert issue("X901", "", "m").level == "warning"
    finally:
        CODES.pop("X901", None)
    with pytest.raises(ValueError, match="stage letter"):
        Code(code="Q100", level="error", summary="s")
    with pytest.raises(ValueError, match="only an error can be fatal"):
        Code(code="X902", level="warning", summary="s", fatal=True)
