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


#: What a figure in a report must be as the page shows it (issue 29): no wider in pixels than the
#: page's content times the device pixel ratio (so a figure is drawn at the size it is shown, not
#: shrunk threefold with its text), and wholly on the page.
FIGURES_JS = """
const main = document.querySelector('main');
const style = getComputedStyle(main);
const content = main.clientWidth - parseFloat(style.paddingLeft) - parseFloat(style.paddingRight);
const box = main.getBoundingClientRect();
const left = box.left + parseFloat(style.paddingLeft), right = left + content;
return {content: content, ratio: window.devicePixelRatio, figures: [...document.querySelectorAll('figure img')].map(i => {
  const r = i.getBoundingClientRect();
  return {name: i.getAttribute('data-name'), natural: i.naturalWidth, naturalHeight: i.naturalHeight,
          shown: r.width, left: r.left - left, right: r.right - right, complete: i.complete,
          textPx: parseFloat(i.getAttribute('data-text-px') || 'NaN'), clipped: i.getAttribute('data-clipped') || ''};
})};
"""


def report_figures(driver) -> dict:
    """The open report's content width, pixel ratio and each figure as shown (:data:`FIGURES_JS`)."""
    return driver.execute_script(FIGURES_JS)


def figure_faults(page: dict, *, min_text_px: float = 12.0) -> list[str]:
    """Every way the report's figures break the page rules, one line each (empty: none).

    A figure is too wide when its natural width exceeds the content width times the pixel ratio;
    it spills when its box leaves the content box; its text is too small when the smallest font
    (``data-text-px``: pixels in the PNG) shown at the figure's scale is under 12 CSS px (9 pt).
    """
    out = []
    limit = page["content"] * page["ratio"] + 0.5
    for f in page["figures"]:
        scale = f["shown"] / f["natural"] if f["natural"] else 0.0
        if not f["complete"] or f["natural"] == 0:
            out.append(f"{f['name']}: not loaded")
        elif f["natural"] > limit:
            out.append(f"{f['name']}: {f['natural']} px wide for {page['content']:.0f} px of page")
        if f["right"] > 0.5 or f["left"] < -0.5:  # left and right: from the content box's edges
            out.append(f"{f['name']}: spills out of the page's content ({f['left']:.0f}, {f['right']:.0f} px)")
        if f["textPx"] == f["textPx"] and f["textPx"] * scale < min_text_px - 0.01:
            out.append(f"{f['name']}: smallest text {f['textPx'] * scale:.1f} px as shown")
        if f["clipped"]:
            out.append(f"{f['name']}: text off the canvas: {f['clipped']}")
    return out


def accent_pixels(rgb, accent: str):
    """Boolean mask of ``rgb``'s pixels in the accent's hue, as a plan draws it at any blend (over the
    floor, a wall, a heat map): blue well above red and green, as the accent (``#0050d0``) is and
    nothing else on a plan figure is (``rgb``: ``(h, w, 3)`` uint8)."""
    import numpy as np
    from matplotlib.colors import to_rgb

    r, g, b = np.moveaxis(rgb.astype(float) / 255.0, -1, 0)
    ar, ag, ab = to_rgb(accent)
    assert ab - max(ar, ag) > 0.5, "the test's mask assumes a blue accent"
    return (b - np.maximum(r, g) > 0.22) & (b > 0.45)


def figure_image(driver, name: str):
    """The report figure ``name`` (its ``data-name``) as the page holds it: RGB uint8 pixels."""
    import base64
    import io

    import numpy as np
    from PIL import Image

    src = driver.execute_script(f"return document.querySelector(\"img[data-name='{name}']\").src")
    return np.asarray(Image.open(io.BytesIO(base64.b64decode(src.split(",", 1)[1]))).convert("RGB"))


def console_errors(driver) -> list[str]:
    return [e["message"] for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]


def screenshot_page(driver, html: Path, png: Path, *, height: int = 1500) -> None:
    """The top of the report at ``html`` as the reader first sees it, ``height`` CSS px of it, into ``png``."""
    import time

    driver.set_window_size(1200, height)
    driver.get(Path(html).resolve().as_uri())
    time.sleep(0.3)
    driver.save_screenshot(str(png))


def check_report(driver, html: Path) -> list[str]:
    """Open the report at ``html``; every console error and figure fault (:func:`figure_faults`), one line each."""
    driver.get(Path(html).resolve().as_uri())
    faults = figure_faults(report_figures(driver))
    return [f"console: {e}" for e in console_errors(driver)] + faults
