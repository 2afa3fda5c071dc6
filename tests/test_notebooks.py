"""Every lesson as a Jupyter notebook: generated from its lesson.md and code.py into a temporary
folder (lessons/notebooks.py; nothing generated is kept in the tree), then executed cell by cell
in a Python kernel of this environment (nbclient), with the steppers stepping inline."""

from __future__ import annotations

import re

import pytest

from ploc.lessons import LESSONS, get
from ploc.lessons import notebooks

NUMBERS = [lesson.number for lesson in LESSONS]
CELL_SECONDS = 240  # the longest cell (lesson 3 measures the radius trade-off) takes about 20 s alone


@pytest.mark.parametrize("number", NUMBERS)
def test_the_lesson_notebook_runs(number, tmp_path):
    import nbformat
    from nbclient import NotebookClient

    path, = notebooks.write(tmp_path, [number])
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=CELL_SECONDS, kernel_name="python3", allow_errors=False,
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError, naming the cell, on the first error
    code = [c for c in nb.cells if c.cell_type == "code"]
    printed = "".join(o.get("text", "") for c in code for o in c.outputs if o.output_type == "stream")
    assert printed.strip(), "the lesson's code printed nothing"
    for c in code:
        if c.source.startswith("# the stepper"):  # viz.view inline: a widget (ipywidgets) or a picture
            kinds = {k for o in c.outputs for k in o.get("data", {})}
            assert kinds & {"application/vnd.jupyter.widget-view+json", "image/png"}, (c.source, kinds)


@pytest.mark.parametrize("number", NUMBERS)
def test_the_notebook_holds_the_page_and_nothing_of_the_site_build(number):
    lesson = get(number)
    nb = notebooks.notebook(lesson)
    text = "\n".join(c.source for c in nb.cells if c.cell_type == "markdown")
    page = lesson.page.read_text()
    heading = re.search(r"^# .+$", page, re.M).group(0)
    assert text.startswith(heading)
    for leftover in ("--8<--", "<!-- ploc:", "<!-- standalone", "??? ", "../generated/"):
        assert leftover not in text, leftover
    # every paragraph of prose of the page is in the notebook, word for word
    prose = [p for p in page.split("\n\n") if p and p[0].isalpha() and "--8<--" not in p and "ploc:" not in p]
    missing = [p[:60] for p in prose if p.strip() not in text]
    assert not missing, missing
    assert nb.cells[1].cell_type == "code" and f"ploc.lessons.{lesson.folder.name} import code" in nb.cells[1].source


def test_a_stepper_without_a_notebook_cell_is_an_error(tmp_path, monkeypatch):
    monkeypatch.setitem(notebooks.STEPPERS, "ploc-teaching", None)
    monkeypatch.delitem(notebooks.STEPPERS, "ploc-teaching")
    with pytest.raises(notebooks.NotebookError, match="ploc:stepper ploc-teaching: no notebook cell"):
        notebooks.notebook(get(4))


def test_every_stepper_of_the_docs_has_a_notebook_cell():
    named = {m for lesson in LESSONS for m in re.findall(r"<!-- ploc:stepper (\S+) -->", lesson.page.read_text())}
    assert named <= set(notebooks.STEPPERS) | set(notebooks.STEPPERS_3D)


def test_ploc_lesson_notebooks_writes_them(tmp_path, capsys):
    from ploc.reference.cli.main import main

    assert main(["lesson", "notebooks", "--out", str(tmp_path), "2", "11"]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.ipynb")) == [f"{get(2).name}.ipynb", f"{get(11).name}.ipynb"]
    assert "wrote 2 notebooks" in capsys.readouterr().out
