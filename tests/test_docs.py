"""The docs site, tested like code: built strictly, served on 127.0.0.1, checked in headless Chromium.

One module-scoped build: the docs build step (docs/tools/generate.py: figures and animations from
real traces, lesson outputs) into docs/generated/, then `mkdocs build --strict` into a temporary
folder, served by a Python http.server thread on a free port. Then Debian's chromium (driven by
the playwright package, never `playwright install`) loads every page and fails on a console
error, a failed or non-2xx request, any request that leaves 127.0.0.1, or an image or animation
that did not decode (naturalWidth 0), and clicks through the navigation. The built HTML is also
scanned for resources (scripts, styles, images, fonts) fetched from http(s) URLs: the site must
build and display offline.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import subprocess
import sys
import threading
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import urlparse

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]
PAGES = ["", "quickstart/", "lessons/", *(f"lessons/{p.parent.name}/" for p in sorted(ROOT.glob("lessons/0*/lesson.md"))),
         "executions/", "trace-format/", "reference/cli/", "reference/api-reference/", "reference/api-lessons/",
         "reference/api-viz/", "benchmarks/", "contributing/"]

pytestmark = pytest.mark.xdist_group("docs")  # one worker builds the site once for every test here


def run(*cmd: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1", MPLBACKEND="Agg")
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}"
    return done


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    run(sys.executable, "docs/tools/generate.py")
    out = tmp_path_factory.mktemp("site")
    run(str(Path(sys.executable).parent / "mkdocs"), "build", "--strict", "--site-dir", str(out))
    return out


@pytest.fixture(scope="module")
def server(site):
    handler = functools.partial(Quiet, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()


class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} not found: install Debian's chromium (listed in .ci/apt-packages.txt)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield b
        b.close()


class Resources(HTMLParser):
    """Every URL a page would fetch on its own (not the links a reader may follow)."""

    FETCHING = {"script": ("src",), "img": ("src", "srcset"), "source": ("src", "srcset"), "video": ("src", "poster"),
                "audio": ("src",), "iframe": ("src",), "embed": ("src",), "object": ("data",), "input": ("src",)}
    LINK_RELS = {"stylesheet", "icon", "preload", "prefetch", "preconnect", "dns-prefetch", "manifest", "modulepreload",
                 "apple-touch-icon"}

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []

    def handle_starttag(self, tag, attrs) -> None:
        attrs = dict(attrs)
        for name in self.FETCHING.get(tag, ()):
            if attrs.get(name):
                self.urls += [u.strip().split(" ")[0] for u in attrs[name].split(",")]
        if tag == "link" and set((attrs.get("rel") or "").split()) & self.LINK_RELS and attrs.get("href"):
            self.urls.append(attrs["href"])
        if attrs.get("style"):
            self.urls += re.findall(r"url\(['\"]?([^'\")]+)", attrs["style"])


def test_site_builds_strictly_with_every_page(site):
    for page in PAGES:
        assert (site / page / "index.html").is_file(), f"page {page or '/'} was not built"
    generated = (ROOT / "docs" / "generated" / "STAMP").read_text().split()
    for name in generated:
        if name.startswith("figures/"):
            assert (site / "generated" / name).stat().st_size > 1000, f"{name}: missing or empty in the site"


def test_nothing_is_fetched_from_the_web(site):
    offenders = []
    for html in site.rglob("*.html"):
        parser = Resources()
        parser.feed(html.read_text(errors="replace"))
        offenders += [f"{html.relative_to(site)}: {u}" for u in parser.urls if urlparse(u).scheme in ("http", "https")
                      or u.startswith("//")]
    for css in site.rglob("*.css"):
        offenders += [f"{css.relative_to(site)}: {u}" for u in re.findall(r"url\(['\"]?((?:https?:)?//[^'\")]+)",
                                                                         css.read_text(errors="replace"))]
    assert not offenders, "the site fetches from the web:\n" + "\n".join(offenders[:20])


def test_generated_code_and_references_are_current(site):
    """The CLI reference lists every subcommand the parser has; API pages have content."""
    from ploc.reference.cli.main import parser

    cli = (site / "reference" / "cli" / "index.html").read_text()
    import argparse

    top = parser()
    names = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name in names:
        assert f"ploc {name}" in cli, f"the CLI reference lacks `ploc {name}`"
    assert "ploc lesson check" in cli
    api = (site / "reference" / "api-reference" / "index.html").read_text()
    for name in ("ploc.reference.spec.config", "ploc.reference.spec.sequential", "compare_traces", "Config"):
        assert name in api, f"the API reference lacks {name}"
    lesson6 = (site / "lessons" / "06_gpu_versions" / "index.html").read_text()
    assert "pack_key" in lesson6 and "gpu/cuda/include/ploc/block/window.h" in lesson6


def built_pages(site: Path) -> list[str]:
    """Every page of the built site (the required PAGES and any page others added), as URL paths."""
    found = {p.parent.relative_to(site).as_posix() for p in site.rglob("index.html")}
    return sorted({"" if rel == "." else rel + "/" for rel in found} | set(PAGES))


def test_every_page_loads_cleanly_in_chromium(site, server, browser):
    page = browser.new_page()
    problems, external = [], []
    origin = urlparse(server).netloc

    def route(r):
        if urlparse(r.request.url).netloc != origin:
            external.append(r.request.url)
            r.abort()
        else:
            r.continue_()

    page.route("**/*", route)
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url} ({r.failure})")
            if urlparse(r.url).netloc == origin else None)
    page.on("response", lambda r: problems.append(f"HTTP {r.status}: {r.url}") if r.status >= 400 else None)
    for path in built_pages(site):
        page.goto(server + path, wait_until="load")
        page.wait_for_load_state("networkidle")
        images = page.eval_on_selector_all(
            "img", "els => els.map(e => [e.getAttribute('src'), e.complete, e.naturalWidth])")
        for src, complete, width in images:
            if not (complete and width > 0):
                problems.append(f"{path}: image {src} did not load")
        if path.startswith("lessons/0") or path == "":
            assert images, f"{path}: a page with figures shows none"
        assert page.locator("h1").count() >= 1, f"{path}: no title"
    page.close()
    assert not external, "requests left 127.0.0.1:\n" + "\n".join(external[:10])
    assert not problems, "\n".join(problems[:20])


NAV = "nav.md-nav--primary a.md-nav__link[href]"


def test_navigation_works(server, browser):
    """Click through the primary navigation, page to page: every link lands on its page."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    page.goto(server, wait_until="load")
    targets = page.eval_on_selector_all(NAV, "els => els.map(e => e.href)")
    targets = list(dict.fromkeys(t.split("#")[0] for t in targets))
    assert len(targets) >= len(PAGES), f"the navigation has only {len(targets)} pages: {targets}"
    for target in targets:
        index = page.evaluate(f"t => [...document.querySelectorAll({NAV!r})].findIndex(e => e.href === t)", target)
        assert index >= 0, f"{page.url}: the navigation has no link to {target}"
        with page.expect_navigation(wait_until="load"):
            page.locator(NAV).nth(index).click(force=True)
        assert page.url == target, f"the link to {target} went to {page.url}"
        assert page.locator("article h1").count() == 1, f"{target}: the page has no title"
        active = page.eval_on_selector_all("nav.md-nav--primary a.md-nav__link--active",
                                           "els => els.map(e => e.href)")
        assert target in active, f"{target}: the navigation does not mark the page as current"
    page.close()
    visited = {urlparse(t).path for t in targets}
    for path in PAGES:
        assert urlparse(server + path).path in visited, f"{path} is not in the navigation"


@pytest.fixture(scope="module")
def screenshots(server, browser):
    """Screenshots of two pages, kept in out/docs-screenshots/ for a human to look at."""
    folder = ROOT / "out" / "docs-screenshots"
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    shots = {}
    for name, path in (("home", ""), ("lesson-04", "lessons/04_the_ploc_loop/")):
        page.goto(server + path, wait_until="networkidle")
        shots[name] = folder / f"{name}.png"
        page.screenshot(path=str(shots[name]), full_page=False)
    page.close()
    return shots


def test_screenshots_are_pictures_of_the_pages(screenshots):
    from PIL import Image

    for name, path in screenshots.items():
        with Image.open(path) as im:
            assert im.size == (1280, 900), name
            colours = im.convert("RGB").resize((64, 45)).getcolors(64 * 45)
            assert colours is not None and len(colours) > 20, f"{name}: the screenshot is nearly blank"


def test_commands_named_in_the_prose_exist():
    """Every `ploc COMMAND` the lessons and pages mention is a real subcommand of the parser."""
    import argparse

    from ploc.reference.cli.main import parser

    commands = set(next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction)).choices)
    own = ("index.md", "quickstart.md", "executions.md", "contributing.md", "lessons/index.md")
    texts = [*ROOT.glob("lessons/*/lesson.md"), *(ROOT / "docs" / name for name in own)]
    named = {(m, p.relative_to(ROOT)) for p in texts for m in re.findall(r"\bploc ([a-z]+)\b", p.read_text())}
    unknown = sorted(f"{path}: ploc {name}" for name, path in named if name not in commands and name != "lab")
    assert not unknown, "pages name commands that do not exist:\n" + "\n".join(unknown)
