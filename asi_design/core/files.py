"""Atomic file output: a file (or a folder) appears complete or not at all.

Every writer (plans, reports, figures, models, run tables) writes to a temporary file beside
its target and renames it into place only on success, so an interrupted command never leaves
a half-written file where a finished one is expected.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from asi_design.core.errors import PlanFormatError

__all__ = ["atomic_folder", "atomic_output"]


class atomic_output:
    """Context manager yielding a temporary path beside ``path``; renamed onto it only on success.

    The temporary keeps the target's suffix, since some writers (pxr) pick the format by it.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.tmp: Path | None = None

    def __enter__(self) -> Path:
        parent = self.path.parent
        if not parent.exists():
            raise PlanFormatError("output folder does not exist", path=str(parent))
        fd, name = tempfile.mkstemp(prefix=f".{self.path.stem}.", suffix=self.path.suffix, dir=parent)
        os.close(fd)
        os.unlink(name)
        self.tmp = Path(name)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        assert self.tmp is not None
        if exc_type is None and self.tmp.exists():
            os.replace(self.tmp, self.path)
        elif self.tmp.exists():
            self.tmp.unlink()


@contextmanager
def atomic_folder(path: str | os.PathLike) -> Iterator[Path]:
    """Yield an empty folder beside ``path`` to fill; on success it replaces ``path`` (and what was there).

    On an error the temporary folder is removed and ``path`` is left as it was. The folder gets
    ordinary permissions (``mkdtemp`` makes a private one).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        yield tmp
        if path.exists():
            shutil.rmtree(path)
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
