"""Screenshot of a report's replay in headless Chromium (the picture in docs/usage.md).

    asi-design evaluate layouts/office.usda --out reports/office
    python examples/replay_screenshot.py reports/office/report.html docs/replay.png --run 0 --time 20

Uses the same Debian chromium and chromedriver as the browser tests (``tests/browser.py``;
``apt-get install -y chromium chromium-driver``); the page opens at ``#replay:run=R,t=T``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # tests/browser.py: the one place that starts Chromium

from tests import browser


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path, help="a report.html with a replay")
    ap.add_argument("png", type=Path, help="the screenshot to write")
    ap.add_argument("--run", type=int, default=0, help="which replayed run (0 = the first in the menu)")
    ap.add_argument("--time", type=float, default=20.0, help="seconds into the incident")
    ap.add_argument("--width", type=int, default=1100)
    args = ap.parse_args()
    why = browser.missing()
    if why:
        print(why, file=sys.stderr)
        return 1
    driver = browser.chromium(width=args.width, height=1400)
    try:
        driver.get(args.report.resolve().as_uri() + f"#replay:run={args.run},t={args.time:g}")
        section = driver.find_element("id", "asi-replay")
        driver.execute_script("arguments[0].scrollIntoView()", section)
        time.sleep(0.3)
        errors = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        if errors:
            print("\n".join(errors), file=sys.stderr)
            return 1
        section.screenshot(str(args.png))
    finally:
        browser.close(driver)
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
