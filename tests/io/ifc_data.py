"""Where the public IFC sample models are, for the optional sample layer (no heavy imports here).

The samples (FZK-Haus, duplex, IfcOpenHouse) are not part of the repository; they live in
``../shared/data/ifc/`` beside the checkout, or wherever ``$ASI_DESIGN_IFC_DIR`` points.
``tests/io/conftest.py`` collects ``test_ifc_samples.py`` only when all three are there, and the
pytest header says which way it went.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["SAMPLE_FILES", "missing_samples", "sample_dir", "sample_layer_line"]

SAMPLE_FILES = ("AC20-FZK-Haus.ifc", "duplex.ifc", "IfcOpenHouse_IFC4.ifc")


def sample_dir() -> Path:
    """``$ASI_DESIGN_IFC_DIR`` when set, else ``../shared/data/ifc`` next to the checkout."""
    env = os.environ.get("ASI_DESIGN_IFC_DIR")
    return Path(env) if env else Path(__file__).resolve().parents[2].parent / "shared" / "data" / "ifc"


def missing_samples() -> list[str]:
    """The sample files not found in :func:`sample_dir` (empty: the sample layer runs)."""
    return [name for name in SAMPLE_FILES if not (sample_dir() / name).is_file()]


def sample_layer_line() -> str:
    """One line for the pytest header: whether tests/io/test_ifc_samples.py is collected, and from where."""
    missing = missing_samples()
    if not missing:
        return (
            f"IFC sample layer: on, tests/io/test_ifc_samples.py reads {len(SAMPLE_FILES)} models from {sample_dir()}"
        )
    return (
        f"IFC sample layer: off, {', '.join(missing)} not in {sample_dir()} "
        "(set ASI_DESIGN_IFC_DIR to the folder to run tests/io/test_ifc_samples.py)"
    )
