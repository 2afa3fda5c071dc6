"""The docs site, tested like code: built strictly, served on 127.0.0.1, checked in headless Chromium.

One module-scoped build: the docs build step (docs/tools/generate.py: figures and animations from
real traces, lesson outputs) into docs/generated/, then `mkdocs build --strict` into a temporary
folder (or the site already built in $PLOC_DOCS_SITE, to check a build by hand), served by a
Python http.server thread on a free port. Then Debian's chromium (driven by
the playwright package, never `playwright install`) loads every page and fails on a console
error, a failed or non-2xx request, any request that leaves 127.0.0.1, or an image or animation
that did not decode (naturalWidth 0), and clicks through the navigation. The built HTML is also
scanned for resources (scripts, styles, images, fonts) fetched from http(s) URLs: the site must
build and display offline. The same site is opened from file:// too, as a student opens a copy on
disk: "Next" goes to the next page and the search finds a lesson (mkdocs-material's offline
plugin, with its WebWorker shim vendored in docs/javascripts/). Static checks of the pages'
sources catch the kinds of slips a reader finds: an image referenced but missing, a caption whose
number disagrees with its alt text or with the run that made the figure.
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
# lessons/lessonNN_slug/lesson.md is the page lessons/NN_slug.html (the name property of a ploc.lessons Lesson).
LESSON_PAGES = [f"lessons/{p.parent.name.removeprefix('lesson')}.html"
                for p in sorted(ROOT.glob("lessons/lesson[0-9][0-9]_*/lesson.md"))]
assert len(LESSON_PAGES) >= 10, f"the lesson pages were not found: {LESSON_PAGES}"
# use_directory_urls is off (pages are NAME.html), so the links also work from file://.
PAGES = ["index.html", "quickstart.html", "lessons/index.html", *LESSON_PAGES,
         "executions.html", "trace-format.html", "reference/cli.html", "reference/api-reference.html",
         "reference/api-lessons.html", "reference/api-viz.html", "benchmarks.html", "contributing.html"]

pytestmark = pytest.mark.xdist_group("docs")  # one worker builds the site once for every test here


def run(*cmd: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1", MPLBACKEND="Agg")
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-6000:]}"
    return done


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    if os.environ.get("PLOC_DOCS_SITE"):
        return Path(os.environ["PLOC_DOCS_SITE"])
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
        assert (site / page).is_file(), f"page {page} was not built"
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

    cli = (site / "reference" / "cli.html").read_text()
    import argparse

    top = parser()
    names = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name in names:
        assert f"ploc {name}" in cli, f"the CLI reference lacks `ploc {name}`"
    assert "ploc lesson check" in cli
    api = (site / "reference" / "api-reference.html").read_text()
    for name in ("ploc.reference.spec.config", "ploc.reference.spec.sequential", "compare_traces", "Config"):
        assert name in api, f"the API reference lacks {name}"
    lesson6 = (site / "lessons" / "06_gpu_versions.html").read_text()
    assert "pack_key" in lesson6 and "gpu/cuda/include/ploc/block/window.h" in lesson6


def built_pages(site: Path) -> list[str]:
    """Every page of the built site (the required PAGES and any page others added), as URL paths."""
    found = {p.relative_to(site).as_posix() for p in site.rglob("*.html")
             if p.name != "404.html" and not p.relative_to(site).parts[0] in ("assets", "generated")}
    return sorted(found | set(PAGES))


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
        # A stepper's later frames are hidden and lazy: a reader's browser fetches them when they
        # show. Make them eager here so every frame is fetched and decoded, and checked like any image.
        page.eval_on_selector_all("img[loading=lazy]", "els => els.forEach(e => { e.loading = 'eager'; })")
        page.wait_for_load_state("networkidle")
        page.wait_for_function("() => [...document.images].every(e => e.complete)", timeout=20_000)
        images = page.eval_on_selector_all(
            "img", "els => els.map(e => [e.getAttribute('src'), e.complete, e.naturalWidth])")
        for src, complete, width in images:
            if not (complete and width > 0):
                problems.append(f"{path}: image {src} did not load")
        if path.startswith("lessons/0") or path == "index.html":
            assert images, f"{path}: a page with figures shows none"
        assert page.locator("h1").count() >= 1, f"{path}: no title"
    page.close()
    assert not external, "requests left 127.0.0.1:\n" + "\n".join(external[:10])
    assert not problems, "\n".join(problems[:20])


NAV = "nav.md-nav--primary a.md-nav__link[href]"


def test_navigation_works(server, browser):
    """Click through the primary navigation, page to page: every link lands on its page."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    page.goto(server + "index.html", wait_until="load")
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
    for name, path in (("home", "index.html"), ("lesson-04", "lessons/04_the_ploc_loop.html")):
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


# ---------------------------------------------------------------------------------------------
# The site opened from disk (file://), as a student opens a copy

def file_page(browser, site: Path, problems: list[str]):
    """A page that records errors and refuses (and records) any request that is not file://."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})

    def route(r):
        if not r.request.url.startswith("file://"):
            problems.append(f"request left the disk: {r.request.url}")
            r.abort()
        else:
            r.continue_()

    page.route("**/*", route)
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
    return page


def test_next_goes_to_the_next_page_from_disk(site, browser):
    """Every lesson's "Next" footer link, clicked in a page opened from file://, opens the next page."""
    problems: list[str] = []
    page = file_page(browser, site, problems)
    order = ["lessons/index.html", *LESSON_PAGES]
    for here, there in zip(order, order[1:]):
        page.goto((site / here).as_uri(), wait_until="load")
        with page.expect_navigation(wait_until="load"):
            page.locator("a.md-footer__link--next").click()
        assert page.url == (site / there).as_uri(), f"Next on {here} went to {page.url}, not {there}"
        assert page.locator("article h1").count() == 1, f"{there}: no title (a directory listing?)"
    page.close()
    assert not problems, "\n".join(problems[:10])


def test_a_lessons_stepper_steps_from_disk_with_its_controls_on_screen(site, browser):
    """Lesson 4's stepper opened from file://: the arrow keys and "next" step it, the label follows
    the frame, and frame, label and buttons fit one screen (a class sees the controls)."""
    problems: list[str] = []
    page = file_page(browser, site, problems)
    page.set_viewport_size({"width": 1280, "height": 800})
    page.goto((site / "lessons/04_the_ploc_loop.html").as_uri(), wait_until="load")
    stepper = page.locator('.ploc-stepper[data-name="ploc-teaching"]')
    stepper.scroll_into_view_if_needed()
    stepper.focus()
    count = stepper.locator(".ploc-stepper-count")
    first = count.inner_text()
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    stepper.get_by_role("button", name="next").click()
    assert count.inner_text().split("/")[0].strip() == "4" and first.split("/")[0].strip() == "1", (first, count.inner_text())
    src = stepper.locator("img.ploc-current").get_attribute("src")
    assert src.endswith("ploc-teaching/003.png"), src
    assert stepper.locator(".ploc-stepper-label").inner_text() == stepper.locator("img.ploc-current").get_attribute("alt")
    box = stepper.bounding_box()
    assert box["height"] <= 800, f"the stepper is {box['height']:.0f} px tall: its controls leave an 800 px screen"
    # Full screen: the label sits above the frame (never over the frame's own title), the controls below.
    stepper.get_by_role("button", name="full screen").click()
    page.wait_for_function("document.fullscreenElement !== null")
    label, frame, bar = (stepper.locator(s).bounding_box() for s in (".ploc-stepper-label", "img.ploc-current",
                                                                      ".ploc-stepper-bar"))
    assert label["y"] + label["height"] <= frame["y"] + 1 and frame["y"] + frame["height"] <= bar["y"] + 1, (label, frame, bar)
    assert bar["y"] + bar["height"] <= page.viewport_size["height"] + 1, bar
    page.close()
    assert not problems, "\n".join(problems[:10])


def test_search_works_from_disk(site, browser):
    problems: list[str] = []
    page = file_page(browser, site, problems)
    page.goto((site / "lessons" / "03_morton_and_search.html").as_uri(), wait_until="load")
    page.wait_for_timeout(300)  # the theme's scripts bind their keys after load
    page.keyboard.press("s")  # mkdocs-material's search key
    page.wait_for_timeout(300)
    page.keyboard.type("mutual pair")
    page.wait_for_selector(".md-search-result__item", timeout=20_000)
    results = page.locator(".md-search-result__item")
    assert results.count() >= 1
    first = results.first.inner_text()
    assert "mutual" in first.lower(), first
    folder = ROOT / "out" / "screens"
    folder.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(folder / "file-search.png"))
    with page.expect_navigation(wait_until="load"):
        results.first.locator("a").first.click()
    assert page.url.startswith("file://") and page.locator("article h1").count() == 1
    page.close()
    assert not problems, "\n".join(problems[:10])


def test_the_content_column_fits_code(site, browser):
    """A 1400 px window gives the lesson text at least 900 px, and lesson 4's two listings sit side by side."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    page.goto((site / "lessons" / "04_the_ploc_loop.html").as_uri(), wait_until="load")
    width = page.evaluate("() => document.querySelector('article').getBoundingClientRect().width")
    assert width >= 900, f"the content column is {width:.0f} px wide"
    page.evaluate("() => document.querySelectorAll('details').forEach(d => d.open = true)")
    boxes = page.eval_on_selector_all(".ploc-side-by-side > .highlight, .ploc-side-by-side > div",
                                      "els => els.map(e => e.getBoundingClientRect()).map(r => [r.left, r.top])")
    assert len(boxes) >= 2, "lesson 4 has no side-by-side listings"
    assert boxes[1][0] > boxes[0][0] + 200 and abs(boxes[1][1] - boxes[0][1]) < 5, f"stacked, not side by side: {boxes}"
    page.close()


# ---------------------------------------------------------------------------------------------
# The pages' sources: images that exist, captions that agree with their figures

IMAGE = re.compile(r"!\[(?P<alt>[^\]]*)\]\((?P<src>[^)\s]+)\)")


def page_sources() -> list[tuple[Path, str]]:
    """(source file, its URL path in the site) of every lesson page and of the docs pages."""
    from ploc.lessons import LESSONS

    rows = [(x.page, f"lessons/{x.name}.html") for x in LESSONS]
    assert rows, "no lesson pages found"
    for p in sorted((ROOT / "docs").rglob("*.md")):
        rel = p.relative_to(ROOT / "docs")
        if rel.parts[0] not in ("generated", "tools"):
            rows.append((p, rel.with_suffix(".html").as_posix()))
    return rows


STEPPER = re.compile(r"^[ \t]*<!-- ploc:stepper (?P<name>\S+) -->$", re.MULTILINE)
STEPPERS = ROOT / "docs" / "generated" / "steppers"


def with_steppers(text: str, url: str) -> str:
    """A page's source with each `<!-- ploc:stepper NAME -->` replaced by the snippet the docs build
    step wrote (docs/generated/steppers/NAME.top.txt, paths from docs/), its frames' paths made
    relative to the page's URL, as the site must show them (docs/tools/hooks.py)."""
    def snippet(m: re.Match) -> str:
        path = STEPPERS / f"{m['name']}.top.txt"
        assert path.is_file(), f"{url}: ploc:stepper {m['name']}: {path.relative_to(ROOT)} was not written"
        return path.read_text().replace("](generated/steppers/", "](" + "../" * url.count("/") + "generated/steppers/")

    return STEPPER.sub(snippet, text)


def test_every_image_a_page_shows_is_in_the_site(site):
    missing = []
    for source, url in page_sources():
        for m in IMAGE.finditer(with_steppers(source.read_text(), url)):
            src = m["src"]
            if urlparse(src).scheme:
                continue
            target = (site / url).parent / src
            if not target.resolve().is_file():
                missing.append(f"{source.relative_to(ROOT)}: {src}")
    assert not missing, "images referenced but missing from the site:\n" + "\n".join(missing)


COUNTED = re.compile(r"\b(\d+)\s+(copies|primitives|triangles|boxes|clusters|slots)\b")


def figure_captions(text: str):
    """(alt text, the caption: the paragraph just before or after the image) of every image."""
    blocks = [b.strip() for b in re.split(r"\n\s*\n", text)]
    for k, block in enumerate(blocks):
        m = IMAGE.search(block)
        if m:
            near = " ".join(blocks[max(0, k - 1):k] + blocks[k + 1:k + 2])
            yield m["alt"], near, m["src"]


def test_captions_agree_with_their_alt_text():
    """"12 copies" in a caption and "16 copies" in the image's alt text cannot both be right."""
    wrong = []
    for source, _ in page_sources():
        for alt, near, src in figure_captions(source.read_text()):
            for number, noun in COUNTED.findall(alt):
                said = {n for n, w in COUNTED.findall(near) if w == noun}
                if said and number not in said:
                    wrong.append(f"{source.relative_to(ROOT)}: {src}: alt says {number} {noun}, the caption {sorted(said)}")
    assert not wrong, "\n".join(wrong)


def test_captions_agree_with_the_runs_that_made_the_figures(site):
    """Numbers a caption states about a generated figure, read back from what made the figure: a
    stepper's own caption and its first frame's label (the trace's iteration count, "(of N)"),
    against the two paragraphs of the page just before it."""
    checked = 0
    for source, url in page_sources():
        text = source.read_text()
        for m in STEPPER.finditer(text):
            snippet = (STEPPERS / f"{m['name']}.top.txt").read_text()
            caption = re.search(r'ploc-stepper-caption">([^<]*)<', snippet)
            caption = caption[1] if caption else ""
            frames = [alt for alt, _ in re.findall(r"!\[((?:[^\]\\]|\\.)*)\]\(([^)]+)\)", snippet)]
            near = " ".join([b.strip() for b in re.split(r"\n\s*\n", text[:m.start()])][-2:])
            where = f"{source.relative_to(ROOT)}: stepper {m['name']}"
            for number, noun in COUNTED.findall(caption):
                said = {n for n, w in COUNTED.findall(near) if w == noun}
                assert not said or said == {number}, f"{where} is of {number} {noun}; the text says {sorted(said)}"
                checked += bool(said)
            total = re.search(r"\(of (\d+)\)", frames[0]) if frames else None
            said = set(re.findall(r"\b(\d+) iterations\b", near))
            if total and said:
                assert said == {total[1]}, f"{where}: the run took {total[1]} iterations; the text says {sorted(said)}"
                checked += 1
            radius = re.search(r"r = (\d+)", caption)
            said = set(re.findall(r"\br = (\d+)", near))
            if radius and said:
                assert said == {radius[1]}, f"{where}: the run has r = {radius[1]}; the text says r = {sorted(said)}"
    # Lesson 7's two steppers: 12 copies, 11 iterations (paper), 4 (robust): each number checked.
    assert checked >= 4, f"only {checked} stepper numbers checked: the ties steppers' text lost its numbers?"
    # Lesson 4's table and its figure: the caption names the slots the table prints.
    from ploc import lessons

    lesson4 = lessons.get(4).page.read_text()
    import contextlib
    import io

    from ploc import lessons

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        lessons.load_code(4).main()
    first, last = re.search(r"slots (\d+) \.\. (\d+)", out.getvalue()).groups()
    assert f"slots {first} .. {last}" in lesson4, f"lesson 4 prints slots {first} .. {last}; its text says otherwise"
