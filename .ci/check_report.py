"""Open the study's HTML report in headless Chromium as a reader would, and check it.

    python .ci/check_report.py results/report.html results/figures [--shots DIR]

Passes when the page loads with no console error, no uncaught exception and no
failed request, and every figure in the figures folder (each ``*.png``) is
reachable from a category under RESULTS and renders as an image with a
non-zero size. Uses the distribution's Chromium (``/usr/bin/chromium``)
driven by Playwright; prints one line per figure and exits 1 on any failure.
"""

import argparse
import sys
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
# no background services: this machine has no network beyond the package registries
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def check_report(report, figures_dir, shots=None):
    from playwright.sync_api import sync_playwright

    expected = sorted(p.stem for p in Path(figures_dir).glob("*.png"))
    if not expected:
        return [f"no PNG figures in {figures_dir}"], {}
    url = Path(report).resolve().as_uri()
    problems, shown = [], {}
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.on("console", lambda m: m.type == "error" and problems.append(f"console error: {m.text}"))
        page.on("pageerror", lambda exc: problems.append(f"uncaught exception: {exc}"))
        page.on("requestfailed", lambda r: problems.append(f"failed request: {r.url[:120]}"))
        page.goto(url, wait_until="load")
        page.wait_for_selector("text=RESULTS", timeout=30_000)
        if shots:
            page.screenshot(path=str(Path(shots) / "report_landing.png"))
        # the sidebar lists one link per result category after the "Results" heading
        categories = page.evaluate(
            """() => {
                const heads = Array.from(document.querySelectorAll('li'))
                    .filter(e => e.textContent.trim().toLowerCase() === 'results');
                if (!heads.length) return [];
                const names = [];
                for (let li = heads[0].nextElementSibling; li; li = li.nextElementSibling) {
                    const a = li.querySelector('a');
                    if (!a) break;
                    names.push(a.textContent.trim());
                }
                return names;
            }"""
        )
        if not categories:
            problems.append("no result categories under RESULTS")
        for category in categories:
            page.goto(url, wait_until="load")
            page.get_by_text(category, exact=True).first.click()
            page.wait_for_selector("a[iconname=eye]", timeout=10_000)
            names = [t.strip() for t in page.locator("tr td:first-child").all_inner_texts()]
            for name in names:
                page.locator("tr", has_text=name).first.locator("a[iconname=eye]").click()
                image = page.locator(f"img[src*='filename={name}.png']")
                try:
                    image.wait_for(state="visible", timeout=10_000)
                    size = image.evaluate(
                        "e => e.complete ? [e.naturalWidth, e.naturalHeight, e.clientWidth] : [0, 0, 0]")
                except Exception as exc:  # a figure that never appears is a failure, named below
                    size = [0, 0, 0]
                    problems.append(f"{category} / {name}: no image shown ({type(exc).__name__})")
                if min(size) > 0:
                    shown[name] = (category, size)
                    if shots and len(shown) == 1:
                        page.screenshot(path=str(Path(shots) / f"report_{name}.png"))
                else:
                    problems.append(f"{category} / {name}: image did not render (size {size})")
        browser.close()
    missing = [name for name in expected if name not in shown]
    if missing:
        problems.append(f"figures not shown in the report: {missing}")
    return problems, shown


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("figures")
    parser.add_argument("--shots", default=None, help="folder for screenshots of the landing page and one figure")
    args = parser.parse_args(argv)
    if args.shots:
        Path(args.shots).mkdir(parents=True, exist_ok=True)
    try:
        problems, shown = check_report(args.report, args.figures, args.shots)
    except Exception as exc:  # a page that never loads, a browser that does not start
        problems, shown = [f"{type(exc).__name__}: {str(exc).splitlines()[0]}"], {}
    for name, (category, (width, height, _)) in sorted(shown.items()):
        print(f"shown: {category} / {name} ({width}x{height} px)")
    for problem in problems:
        print(f"FAIL: {problem}")
    print(f"report check: {len(shown)} figures shown, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
