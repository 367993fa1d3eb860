"""asi-design: how a floor plan fares in an active-shooter incident, before it is built."""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("asi-design")
except PackageNotFoundError:  # running from a source tree without an install
    __version__ = "0.0.0+unknown"

from asi_design.errors import AsiDesignError
from asi_design.floorplan import FloorPlan

__all__ = ["AsiDesignError", "FloorPlan", "__version__"]
