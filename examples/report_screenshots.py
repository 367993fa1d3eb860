"""The three reports as a reader first sees them, checked in headless Chromium (the pictures in docs/usage.md).

    python examples/report_screenshots.py            # the shipped shooter, 100 runs: docs/report_*.png
    python examples/report_screenshots.py --shooter greedy --runs 20 --out /tmp/shots

Writes an evaluate report of the office with wing walls, a comparison of the office with and
without them, and the batch of examples/office_batch.yaml; opens each in Chromium, fails on any
console error or figure that does not fit the page (``tests/browser.py``, the checks the browser
test makes), and saves the top of each page. Uses Debian's chromium and chromedriver
(``apt-get install -y chromium chromium-driver``); nothing is downloaded.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # tests/browser.py: the one place that starts Chromium

from tests import browser

#: Each report: its name and the command line after ``asi-design``.
REPORTS = {
    "evaluate": ["evaluate", "examples/office_wing_walls.yaml"],
    "compare": ["compare", "layouts/office.yaml", "examples/office_wing_walls.yaml"],
    "batch": ["batch", "examples/office_batch.yaml"],
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs", help="where the screenshots go (default docs/)")
    ap.add_argument("--shooter", default=None, help="a shooter name (default: the shipped PPO model)")
    ap.add_argument("--runs", type=int, default=100)
    args = ap.parse_args()
    why = browser.missing()
    if why:
        print(why, file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="asi-reports-") as tmp:
        extra = ["--runs", str(args.runs), "--quiet"] + (["--shooter", args.shooter] if args.shooter else [])
        for name, cmd in REPORTS.items():
            subprocess.run(
                [sys.executable, "-m", "asi_design", *cmd, *extra, "--out", f"{tmp}/{name}"],
                cwd=ROOT,
                check=True,
                stdout=subprocess.DEVNULL,
            )
        driver = browser.chromium(width=1200, height=1500)
        try:
            failed = False
            for name in REPORTS:
                html = Path(tmp) / name / "report.html"
                for line in browser.check_report(driver, html):
                    print(f"{name}: {line}", file=sys.stderr)
                    failed = True
                browser.screenshot_page(driver, html, args.out / f"report_{name}.png")
                print(f"wrote {args.out / f'report_{name}.png'}")
        finally:
            browser.close(driver)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
