"""A real headless Chromium for page tests and screenshots: Debian's chromium and chromedriver via selenium.

Nothing here downloads a browser or a driver: selenium is handed ``/usr/bin/chromedriver``
(Debian's package, the same version as its chromium), so selenium-manager never runs. Where
either is missing, :func:`missing` says what to install; tests skip with that line, unless
``ASI_DESIGN_REQUIRE_BROWSER=1`` (set by ``.ci/run``) makes them fail, so CI cannot pass
without having run them.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

INSTALL = "apt-get install -y chromium chromium-driver"
REQUIRE_ENV = "ASI_DESIGN_REQUIRE_BROWSER"
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-dev-shm-usage",
)


def _binary(*names: str) -> str | None:
    for name in names:
        found = shutil.which(name) or (f"/usr/bin/{name}" if Path(f"/usr/bin/{name}").exists() else None)
        if found:
            return found
    return None


def missing() -> str | None:
    """Why no browser test can run here (one line naming the install command), or None."""
    try:
        import selenium  # noqa: F401 - the test extra
    except ImportError:
        return "selenium is not installed: pip install -e '.[test]'"
    if _binary("chromium", "chromium-browser") is None:
        return f"headless Chromium not found: {INSTALL}"
    if _binary("chromedriver") is None:
        return f"chromedriver not found: {INSTALL}"
    return None


def chromium(width: int = 1200, height: int = 1000):
    """A started headless Chromium (``selenium.webdriver.Chrome``) with a fresh profile; ``quit()`` it.

    Its browser log (``driver.get_log("browser")``) holds every console message and page error.
    """
    from selenium import webdriver  # the test extra; imported here so a machine without it can skip
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = _binary("chromium", "chromium-browser")
    profile = tempfile.mkdtemp(prefix="asi-chromium-")
    for flag in (*FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}"):
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(_binary("chromedriver")), options=opts)
    driver._asi_profile = profile
    return driver


def close(driver) -> None:
    """Quit ``driver`` and remove its profile folder."""
    profile = getattr(driver, "_asi_profile", None)
    driver.quit()
    if profile:
        shutil.rmtree(profile, ignore_errors=True)


def required() -> bool:
    return os.environ.get(REQUIRE_ENV, "") not in ("", "0")
