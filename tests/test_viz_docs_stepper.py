"""The docs' steppers (docs/tools/stepper.py, stepper.js): frames from a real trace, snippets a page
includes, and the controls a teacher drives, checked in headless Chromium from file://.

One small stepper (four frames of builtin:copies:n=12) is written once for the module; the page
checks drive it with keys and buttons, as a teacher would, and read back which frame shows."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from conftest import cached_build  # noqa: E402
from ploc.viz import views as viewlib  # noqa: E402
from ploc.viz.steps import Step  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "tools"))
import stepper  # noqa: E402

CHROMIUM = Path("/usr/bin/chromium")


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    trace = cached_build("builtin:copies:n=12", "vectorized", 2, "paper", "1").trace
    frames = [stepper.Frame(trace, Step("nearest_neighbours", k), f"frame {k}: nearest_neighbours:{k} [copies]",
                            ("window",)) for k in range(4)]
    out = tmp_path_factory.mktemp("docs")
    return out, stepper.write(out, "copies", frames, fps=8, caption="twelve copies")


def test_frames_are_twice_the_old_resolution_and_snippets_list_them(written):
    out, paths = written
    frames = sorted((out / "steppers" / "copies").glob("*.png"))
    assert [f.name for f in frames] == ["000.png", "001.png", "002.png", "003.png"]
    width, height = viewlib.figure_size(1, ("window",))
    with Image.open(frames[0]) as im:
        assert abs(im.width - 144 * width) <= 2 and abs(im.height - 144 * height) <= 2, \
            "144 pixels per figure inch: twice the old GIFs' 72"
    fig = stepper.figure(viewlib.DEFAULT_VIEWS)
    assert fig.get_figwidth() * fig.dpi >= 2 * 676, "the default frame: twice the old 676 px GIFs"
    lesson = (out / "steppers" / "copies.txt").read_text()
    top = (out / "steppers" / "copies.top.txt").read_text()
    images = re.findall(r"!\[([^\n]*?)\]\(([^)]+)\)", lesson)
    assert [src for _, src in images] == [f"../generated/steppers/copies/{n:03d}.png" for n in range(4)]
    assert images[0][0] == r"frame 0: nearest_neighbours:0 \[copies\]", "the label is the alt text, brackets escaped"
    assert re.findall(r"\]\(([^)]+)\)", top)[0] == "generated/steppers/copies/000.png"
    for text in (lesson, top):
        assert "<script>" in text and "plocStepper" in text and "<style>" in text, "JS and CSS inlined"
        assert "fetch(" not in text and "XMLHttpRequest" not in text, "nothing is fetched at run time"
        block = text[text.index("<script>"):text.index("</script>")]
        assert "\n\n" not in block, "a blank line would end Markdown's raw HTML block"


def test_snippets_build_in_mkdocs_strictly(written, tmp_path):
    """A page one folder down and one at the top include the snippets; strict mode checks the images."""
    out, _ = written
    docs = tmp_path / "docs"
    (docs / "lessons").mkdir(parents=True)
    (docs / "generated").symlink_to(out)
    (docs / "index.md").write_text('# Home\n\n--8<-- "docs/generated/steppers/copies.top.txt"\n')
    (docs / "lessons" / "a.md").write_text('# A\n\nBefore.\n\n--8<-- "docs/generated/steppers/copies.txt"\n\nAfter.\n')
    (tmp_path / "mkdocs.yml").write_text(
        "site_name: t\ndocs_dir: docs\nstrict: true\nuse_directory_urls: false\ntheme:\n  name: material\n"
        "  font: false\nmarkdown_extensions:\n  - attr_list\n  - md_in_html\n  - pymdownx.snippets:\n"
        "      base_path: [\".\"]\n      check_paths: true\nnav:\n  - index.md\n  - lessons/a.md\n")
    done = subprocess.run([str(Path(sys.executable).parent / "mkdocs"), "build", "--strict", "-d", "site"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr[-3000:]
    page = (tmp_path / "site" / "lessons" / "a.html").read_text()
    assert len(re.findall(r'<img alt="frame \d[^"]*" [^>]*src="../generated/steppers/copies/00\d.png"', page)) == 4
    assert 'class="ploc-stepper"' in page and "Before." in page and "After." in page
    home = (tmp_path / "site" / "index.html").read_text()
    assert 'src="generated/steppers/copies/000.png"' in home


@pytest.fixture(scope="module")
def page(written):
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} not found: install Debian's chromium (listed in .ci/apt-packages.txt)")
    from playwright.sync_api import sync_playwright

    out, _ = written
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=["--no-sandbox", "--disable-gpu"])
        tab = browser.new_page(viewport={"width": 1400, "height": 900})
        errors: list[str] = []
        tab.on("pageerror", lambda e: errors.append(str(e)))
        tab.goto((out / "steppers" / "copies.html").as_uri())
        tab.errors = errors
        yield tab
        browser.close()


def shown(tab) -> tuple[int, str, str]:
    """(index of the visible frame, the label, the count) as the reader sees them."""
    visible = tab.eval_on_selector_all(".ploc-stepper img", "els => els.map(e => e.offsetParent !== null)")
    assert sum(visible) == 1, f"exactly one frame shows, not {sum(visible)}"
    return (visible.index(True), tab.inner_text(".ploc-stepper-label"), tab.inner_text(".ploc-stepper-count"))


def test_keys_buttons_and_slider_drive_the_stepper_from_file(page):
    tab = page
    assert shown(tab) == (0, "frame 0: nearest_neighbours:0 [copies]", "1 / 4")
    tab.focus(".ploc-stepper")
    tab.keyboard.press("ArrowRight")
    assert shown(tab)[:2] == (1, "frame 1: nearest_neighbours:1 [copies]")
    tab.keyboard.press("End")
    assert shown(tab)[0] == 3 and tab.is_disabled("text=next ▶")
    tab.keyboard.press("ArrowRight")
    assert shown(tab)[0] == 3, "clamped at the last frame"
    tab.keyboard.press("Home")
    assert shown(tab)[0] == 0 and tab.is_disabled("text=◀ prev")
    tab.click("text=next ▶")
    assert shown(tab)[0] == 1
    tab.click("text=◀ prev")
    assert shown(tab)[0] == 0
    tab.eval_on_selector(".ploc-stepper-slider", "s => { s.value = 2; s.dispatchEvent(new Event('input')); }")
    assert shown(tab) == (2, "frame 2: nearest_neighbours:2 [copies]", "3 / 4")
    tab.focus(".ploc-stepper")
    tab.keyboard.press("Home")
    tab.keyboard.press(" ")  # play at 8 frames a second: the last frame within a second
    assert tab.inner_text(".ploc-stepper-button >> nth=1").endswith("pause")
    tab.wait_for_function("document.querySelector('.ploc-stepper-count').textContent === '4 / 4'", timeout=5000)
    tab.wait_for_function("document.querySelectorAll('.ploc-stepper-button')[1].textContent.endsWith('play')",
                          timeout=5000)
    assert tab.errors == []


def test_a_link_opens_the_stepper_at_a_frame(page, written):
    out, _ = written
    page.goto((out / "steppers" / "copies.html").as_uri() + "#copies=3")
    page.reload()
    assert shown(page) == (2, "frame 2: nearest_neighbours:2 [copies]", "3 / 4")
