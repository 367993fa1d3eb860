"""The other half of the documents the docs test runs (``tests/docs/test_docs_run.py`` has the rules).

A test file stays on one pytest-xdist worker (``--dist loadfile``); these documents take about as
long as the rest, so splitting them off lets the two workers run the two halves side by side.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.docs.test_docs_run import DOCS, SECOND, run_document

MORE = [d for d in DOCS if d.name in SECOND]


@pytest.mark.parametrize("doc", MORE, ids=[d.name for d in MORE])
def test_document_runs(doc: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run_document(doc, tmp_path, monkeypatch)
