"""The report page as a reader's browser shows it: headless Chromium (Debian's package, `make
setup` installs it where it can) driven by Playwright. `browser_problems` loads a page file with
every request outside the page itself refused and recorded, and reports what a reader would see
go wrong: a network request, an image that does not decode, a script or console error, content
wider than the window, an empty page."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("MPSFDM_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
WIDTH = 1280  # a laptop window [CSS px]


def require_browser() -> str:
    """The Chromium executable; the test is skipped without one, except in CI (CI=true), where a
    missing browser fails: `make setup` is meant to have installed it."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("playwright is not installed (pip install -e '.[test]')")
        pytest.skip("playwright is not installed")
    if not CHROMIUM:
        if os.environ.get("CI"):
            pytest.fail("no chromium on PATH (apt-get install chromium, or set MPSFDM_CHROMIUM)")
        pytest.skip("no chromium on PATH")
    return CHROMIUM


def browser_problems(page_file: Path, screenshot: Path | None = None) -> list[str]:
    """What goes wrong when `page_file` is opened in headless Chromium at WIDTH px (empty: nothing)."""
    from playwright.sync_api import sync_playwright
    problems: list[str] = []
    page_url = Path(page_file).resolve().as_uri()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=require_browser(), args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": WIDTH, "height": 900})

            def refuse(route):
                if route.request.url != page_url:
                    problems.append(f"network request: {route.request.url[:80]}")
                    return route.abort()
                return route.continue_()
            page.route("**/*", refuse)
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text[:80]}") if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(f"script error: {e}"))
            page.goto(page_url, wait_until="load")
            broken = page.evaluate("() => Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0))"
                                   ".map(i => i.alt || i.src.slice(0, 60))")
            problems += [f"image does not load: {b[:80]}" for b in broken]
            if page.evaluate("() => document.images.length") == 0:
                problems.append("no image on the page")
            wide = page.evaluate("() => Math.max(document.documentElement.scrollWidth, document.body.scrollWidth)")
            if wide > WIDTH + 1:
                problems.append(f"content {wide} px wide in a {WIDTH} px window")
            if page.evaluate("() => document.body.innerText.trim().length") < 20:
                problems.append("the page renders no text")
            if screenshot is not None:
                page.screenshot(path=str(screenshot), full_page=True)
        finally:
            browser.close()
    return problems
