"""Open ``report.html`` in headless Chromium, check it, and write screenshots for review.

    python -m colorshift.validation.report.screenshots RESULTS_DIR_OR_REPORT --out OUT [--width 1400]

writes ``OUT/page.png`` (the whole page), ``OUT/figure-NN.png`` (each figure as the browser shows
it), ``OUT/index.txt`` (each file with the figure's alt text) and ``OUT/checks.json`` (what
:func:`check_report` found), and exits 1 if a check failed. Needs Playwright (the ``test`` extra)
and a Chromium: Debian's ``chromium`` package (``scripts/bootstrap.sh`` installs it where it is
root) or ``$COLORSHIFT_CHROMIUM``; Playwright's own browser download is not needed.

:func:`check_report` is what ``tests/validation/test_report_browser.py`` asserts on: the page loads
with the network blocked, every image decodes (natural width > 0), no console error, no
horizontal overflow at the width given, and the D_max summary table is there when the sweep has a
``dmax.csv``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

from colorshift.errors import InputError

CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium() -> str | None:
    """A Chromium executable: ``$COLORSHIFT_CHROMIUM``, else the first of :data:`CANDIDATES` on PATH."""
    env = os.environ.get("COLORSHIFT_CHROMIUM")
    if env:
        return env if Path(env).exists() else None
    for c in CANDIDATES:
        p = shutil.which(c)
        if p:
            return p
    return None


def why_not_available() -> str | None:
    """None where a browser check can run, else why not (for a skip message)."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install -e '.[test]')"
    if find_chromium() is None:
        return ("no Chromium found (apt-get install chromium, as scripts/bootstrap.sh does as root, "
                "or set COLORSHIFT_CHROMIUM)")
    return None


def _report_path(target) -> Path:
    p = Path(target)
    if p.is_dir():
        p = p / "report.html"
    if not p.is_file():
        raise InputError(f"{p} is not a report.html (give the file or its results directory)")
    return p.resolve()


def check_report(target, *, width: int = 1400, height: int = 900, out=None) -> dict:
    """Open the report at ``width`` px with all network requests blocked; return the checks (and,
    with ``out``, write the screenshots). Keys: ``images`` (count), ``broken_images`` (alt texts
    of images with natural width 0), ``console_errors``, ``page_errors``, ``requests`` (blocked
    non-file requests), ``overflow_px`` (scrollWidth - innerWidth), ``dmax_summary`` (the table's
    presence), ``min_font_px`` (smallest computed text size), ``ok``."""
    reason = why_not_available()
    if reason:
        raise InputError(f"cannot check the report in a browser: {reason}")
    from playwright.sync_api import sync_playwright

    path = _report_path(target)
    res = {"report": str(path), "width": width, "console_errors": [], "page_errors": [], "requests": []}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=find_chromium(), headless=True,
                                     args=["--no-sandbox", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            page.on("console", lambda m: res["console_errors"].append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: res["page_errors"].append(str(e)))

            def route(r):
                if r.request.url.startswith(("file:", "data:")):
                    r.continue_()
                else:
                    res["requests"].append(r.request.url)
                    r.abort()

            page.route("**/*", route)
            page.goto(path.as_uri(), wait_until="load")
            info = page.evaluate("""() => {
                const imgs = [...document.images];
                const sizes = [...document.querySelectorAll('p,li,td,th,caption,figcaption,h1,h2,h3,summary')]
                    .filter(e => e.textContent.trim()).map(e => parseFloat(getComputedStyle(e).fontSize));
                return {images: imgs.length,
                        broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt),
                        overflow: document.documentElement.scrollWidth - window.innerWidth,
                        dmax: !!document.querySelector('table#dmax-summary'),
                        nan: /\\bnan\\b/i.test(document.body.innerText),
                        font: sizes.length ? Math.min(...sizes) : null,
                        alts: imgs.map(i => i.alt)};
            }""")
            res.update(images=info["images"], broken_images=info["broken"], overflow_px=info["overflow"],
                       dmax_summary=info["dmax"], nan_in_text=info["nan"], min_font_px=info["font"])
            if out is not None:
                o = Path(out)
                o.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(o / "page.png"), full_page=True)
                lines = [f"page.png\twhole page at {width} px"]
                for k, fig in enumerate(page.query_selector_all("figure")):
                    name = f"figure-{k + 1:02d}.png"
                    fig.scroll_into_view_if_needed()
                    fig.screenshot(path=str(o / name))
                    lines.append(f"{name}\t{info['alts'][k] if k < len(info['alts']) else ''}")
                (o / "index.txt").write_text("\n".join(lines) + "\n")
        finally:
            browser.close()
    res["ok"] = (not res["broken_images"] and not res["console_errors"] and not res["page_errors"]
                 and not res["requests"] and res["overflow_px"] <= 0 and res["images"] > 0)
    if out is not None:
        (Path(out) / "checks.json").write_text(json.dumps(res, indent=1) + "\n")
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m colorshift.validation.report.screenshots",
                                 description="Check a report.html in headless Chromium and write "
                                             "screenshots of the page and of each figure for review.")
    ap.add_argument("report", help="report.html or the results directory holding it")
    ap.add_argument("--out", required=True, help="folder for page.png, figure-NN.png, index.txt, checks.json")
    ap.add_argument("--width", type=int, default=1400, help="viewport width in px (default 1400)")
    a = ap.parse_args(argv)
    try:
        res = check_report(a.report, width=a.width, out=a.out)
    except InputError as exc:
        print(f"screenshots: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({k: v for k, v in res.items()}, indent=1))
    print(f"wrote {a.out}/page.png and {a.out}/figure-*.png (see {a.out}/index.txt)")
    return 0 if res["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
