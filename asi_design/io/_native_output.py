"""What native libraries print: caught, so a plan file's problems stay one line or one warning.

pxr (the USD parser) and ifcopenshell report some problems of a file by printing straight to
the process's stderr from C++ ("Warning: in _HelperGetNumericValueFromString at line 843 of
.../textFileFormatParser.cpp -- Integer literal ... out of range"), past Python and past the
command line's one-line errors. Readers run the native part inside :func:`native_stderr`, which
points file descriptor 2 at a temporary file for the while, and turn what was printed into
provenance warnings (``F140``), which ``validate`` lists like any other.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager

from asi_design.core.diagnostics import Issue, issue

__all__ = ["as_warnings", "native_stderr"]


@contextmanager
def native_stderr() -> Iterator[list[str]]:
    """Catch everything written to file descriptor 2 inside the block; the list fills on exit."""
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no real descriptor 2 (an embedding host): let it be
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            try:
                sys.stderr.flush()
            except (OSError, ValueError):
                pass
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(ln for ln in tmp.read().decode("utf-8", "replace").splitlines() if ln.strip())


def as_warnings(lines: list[str], where: str, *, limit: int = 5) -> list[Issue]:
    """Provenance warnings (``F140``) for caught native output: the message after the C++ location,
    at most ``limit`` and a count of the rest."""
    out = []
    for line in lines:
        text = line.split(" -- ", 1)[1] if " -- " in line else line
        out.append(issue("F140", where, " ".join(text.split())))
    if len(out) > limit:
        out = out[:limit] + [issue("F140", where, f"... and {len(out) - limit} more messages")]
    return out
