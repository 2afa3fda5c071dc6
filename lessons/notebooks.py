"""Each lesson as a Jupyter notebook, generated from its lesson.md and code.py (never kept by hand).

`ploc lesson notebooks --out DIR` writes DIR/NN_slug.ipynb for every lesson (or the ones named).
The page's prose becomes Markdown cells; what the site fills in at build time becomes something
the notebook runs or shows itself:

    the lesson's code.py            imported at the top (`code`); its sections appear where the page
                                    shows them, so no answer comes before its exercise
    its printed output (NN.txt)     a cell calling code.main() where the page shows the output
                                    (at the end, for a page that shows none)
    a checker report (check-NN)     a cell running `ploc lesson check` on the quoted wrong file
    <!-- ploc:stepper NAME -->      a cell stepping through the same trace inline with viz.view
    --8<-- "FILE[:SECTION]"         the file's text (or the section, or the line range) inline
    <!-- ploc:source FILE NAME -->  the definition of NAME from FILE, inline
    ??? note "TITLE" blocks         <details> blocks, folded as on the site
    figures from ../generated/      the PNG itself when the site has been built, else a note

The text goes through jupytext (the py:percent format) into a notebook, so the cells are what
jupytext would make of the same script. Notebooks are generated, not committed: a generated
copy beside its sources would be a second copy to keep current. tests/test_notebooks.py
generates every one into a temporary folder and executes it with nbclient.
"""

from __future__ import annotations

import base64
import re
import textwrap
from pathlib import Path

from ploc.lessons import LESSONS, ROOT, Lesson, get

REPOSITORY = ROOT.parent
GENERATED = REPOSITORY / "docs" / "generated"

# The docs' steppers (docs/tools/generate.py draws their frames), as cells that step inline:
# (scene, Config options, views or None for the default ones, extra options of viz.view).
STEPPERS = {
    "ploc-teaching": ("builtin:teaching", dict(radius=3, leaves="adaptive"), None, {}),
    "window-teaching": ("builtin:teaching", dict(radius=3), ("scene", "window"), {"cluster": 21}),
    "tree-teaching": ("builtin:teaching", dict(radius=3), ("scene", "tree"), {"mark": False}),
    "ties-paper": ("builtin:copies:n=12", dict(radius=2, ties="paper"), ("window", "tree"), {}),
    "ties-robust": ("builtin:copies:n=12", dict(radius=2, ties="robust"), ("window", "tree"), {}),
}
STEPPERS_3D = {"ploc-3d-airplane": "builtin:airplane"}

_FRONT_MATTER = re.compile(r"\A---\n.*?\n---\n", re.S)
_STANDALONE = re.compile(r"<!-- standalone -->.*?<!-- /standalone -->\n?", re.S)
_INCLUDE = re.compile(r'^(?P<indent>[ \t]*)--8<-- "(?P<target>[^"]+)"[ \t]*$', re.M)
_FENCED_OUTPUT = re.compile(r'^(?P<indent>[ \t]*)```text\n[ \t]*--8<-- "docs/generated/lessons/(?P<name>[^"]+)\.txt"\n'
                            r'[ \t]*```[ \t]*$', re.M)
_SOURCE = re.compile(r"^(?P<indent>[ \t]*)<!-- ploc:source (?P<file>\S+) (?P<name>\S+) -->[ \t]*$", re.M)
_STEPPER = re.compile(r"^<!-- ploc:stepper (?P<name>\S+) -->[ \t]*$", re.M)
_DIRECTIVE = re.compile(r"^[ \t]*<!-- ploc:(?P<kind>\w+)[^>]*-->[ \t]*$", re.M)
_FIGURE = re.compile(r"!\[(?P<alt>[^\]]*)\]\(\.\./generated/(?P<path>[^)\s]+\.png)\)")
_ADMONITION = re.compile(r'^(?:\?\?\?|!!!)\+? (?P<kind>\w+)(?: "(?P<title>[^"]*)")?[ \t]*\n(?P<body>(?:(?:    .*)?\n)+)',
                         re.M)
_CELL = re.compile("\x00CELL(\\d+)\x00")  # where code cell N goes, between Markdown chunks


class NotebookError(Exception):
    """A lesson page uses something the notebook generator cannot turn into a cell."""


def _section(text: str, name: str) -> str:
    """pymdownx.snippets' named section: the lines between `--8<-- [start:NAME]` and `[end:NAME]`."""
    match = re.search(rf"^.*--8<-- \[start:{re.escape(name)}\].*\n(.*?)^.*--8<-- \[end:{re.escape(name)}\]", text,
                      re.S | re.M)
    if match is None:
        raise NotebookError(f"no section {name!r} in the included file")
    return match.group(1)


def _without_markers(text: str) -> str:
    return "".join(line for line in text.splitlines(keepends=True) if "--8<-- [" not in line)


def included(target: str) -> str:
    """The text `--8<-- "TARGET"` stands for: a file, FILE:SECTION or FILE:FIRST:LAST (lines)."""
    path, *rest = target.split(":")
    file = REPOSITORY / path
    if not file.is_file():
        raise NotebookError(f"--8<-- {target!r}: {path} does not exist")
    text = file.read_text()
    if len(rest) == 2 and all(r.isdigit() for r in rest):
        first, last = map(int, rest)
        return "".join(text.splitlines(keepends=True)[first - 1:last])
    if len(rest) == 1:
        return _section(text, rest[0])
    return _without_markers(text)


def definition(file: str, name: str) -> str:
    """The source of `name` in FILE: a Python def or class by its indentation, else (C++, GLSL) the
    lines from the first line naming it up to the brace that closes it."""
    text = (REPOSITORY / file).read_text()
    lines = text.splitlines(keepends=True)
    if file.endswith(".py"):
        import ast

        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)) and node.name == name:
                start = min([node.lineno] + [d.lineno for d in node.decorator_list])
                return "".join(lines[start - 1:node.end_lineno])
        raise NotebookError(f"ploc:source {file} {name}: no such definition")
    pattern = re.compile(rf"\b{re.escape(name)}\b")
    for k, line in enumerate(lines):
        if pattern.search(line) and not line.lstrip().startswith(("//", "*", "#include")):
            depth, opened = 0, False
            for m in range(k, len(lines)):
                depth += lines[m].count("{") - lines[m].count("}")
                opened = opened or "{" in lines[m]
                if opened and depth <= 0:
                    return "".join(lines[k:m + 1])
    raise NotebookError(f"ploc:source {file} {name}: no such definition")


def _language(path: str) -> str:
    return {".py": "python", ".comp": "glsl", ".glsl": "glsl", ".h": "cpp", ".cuh": "cpp", ".cpp": "cpp"}.get(
        Path(path.split(":")[0]).suffix, "text")


def _figure(match: re.Match) -> str:
    path = GENERATED / match.group("path")
    if path.is_file():  # the site was built here: the same picture, inside the notebook
        data = base64.b64encode(path.read_bytes()).decode()
        return f'<img alt="{match.group("alt")}" src="data:image/png;base64,{data}">'
    return f"*(figure: {match.group('alt')}; drawn when the site is built, `make docs-build`)*"


def _admonition(match: re.Match) -> str:
    title = match.group("title") or match.group("kind").capitalize()
    body = textwrap.dedent(match.group("body"))
    return f"<details><summary>{title}</summary>\n\n{body}\n</details>\n"


def _code_cell_for_output(lesson: Lesson, name: str) -> str:
    if name == f"{lesson.number:02d}":
        return f"code.main()  # what `ploc lesson run {lesson.number}` prints"
    wrong = re.fullmatch(r"check-(\d\d)-wrong", name)
    if wrong and int(wrong.group(1)) == lesson.number and lesson.exercise and lesson.exercise.quoted_wrong:
        path = f"lessons/solutions/wrong/{lesson.exercise.quoted_wrong}"
        return ("from ploc.lessons.checker.judge import check\n\n"
                f"# what `ploc lesson check {lesson.number} {path}` prints\n"
                f"print(check({lesson.number}, REPOSITORY / {path!r}, figure=False).report())")
    raise NotebookError(f"lesson {lesson.number} includes docs/generated/lessons/{name}.txt, which no cell makes")


def _stepper_cell(name: str) -> str:
    if name in STEPPERS:
        scene, options, views, extra = STEPPERS[name]
        args = "".join(f", {k}={v!r}" for k, v in extra.items())
        views_arg = f", views={views!r}" if views else ""
        return (f"# the stepper {name}: the same trace the site's frames are drawn from\n"
                f"trace = build(load_scene({scene!r}), Config(**{options!r}), impl=\"vectorized\", record=True).trace\n"
                f"view(trace{views_arg}{args})")
    if name in STEPPERS_3D:
        return (f"# PLOC in 3D ({STEPPERS_3D[name]}): a few of the frames, stepped with a slider\n"
                f"from ploc.viz.stepper3d import notebook_view\n"
                f"trace = build(load_scene({STEPPERS_3D[name]!r}), Config(), impl=\"vectorized\", record=True).trace\n"
                f"notebook_view(trace, clusters=3, depths=(3,))")
    raise NotebookError(f"ploc:stepper {name}: no notebook cell for this stepper (lessons/notebooks.py STEPPERS)")


def percent_script(lesson: Lesson) -> str:
    """The lesson as a py:percent script: Markdown cells from lesson.md, code cells in their places."""
    page = _FRONT_MATTER.sub("", lesson.page.read_text())
    page = _STANDALONE.sub(
        f"> This notebook is generated from `lessons/{lesson.folder.name}/lesson.md` and `code.py` "
        f"(`ploc lesson notebooks`): edit those, not this file. The site's version of the page: "
        f"`make docs-build`, then `site/lessons/{lesson.name}.html`.\n", page, count=1)
    cells: list[str] = []

    def cell(source: str) -> str:
        cells.append(source)
        return f"\n\x00CELL{len(cells) - 1}\x00\n"

    page = _FENCED_OUTPUT.sub(lambda m: cell(_code_cell_for_output(lesson, m.group("name"))), page)
    page = _STEPPER.sub(lambda m: cell(_stepper_cell(m.group("name"))), page)
    page = _SOURCE.sub(lambda m: f"{m.group('indent')}```{_language(m.group('file'))}\n"
                                 + textwrap.indent(definition(m.group("file"), m.group("name")).rstrip("\n"),
                                                   m.group("indent"))
                                 + f"\n{m.group('indent')}```", page)
    page = _INCLUDE.sub(lambda m: textwrap.indent(included(m.group("target")).rstrip("\n"), m.group("indent")), page)
    left = _DIRECTIVE.search(page)
    if left:  # ploc:cli, ploc:lessons, ...: tables the site computes; the notebook points there
        page = _DIRECTIVE.sub(lambda m: f"*(a table the site computes here: `ploc:{m.group('kind')}`)*", page)
    page = _ADMONITION.sub(_admonition, page)
    page = _FIGURE.sub(_figure, page)
    if not any(c.startswith("code.main()") for c in cells):
        page += f"\n## The lesson's code, run\n{cell('code.main()')}"

    setup = ("%matplotlib inline\n"
             "from ploc.lessons import ROOT\n"
             f"from ploc.lessons.{lesson.folder.name} import code  # the lesson's code.py\n"
             "from ploc.reference import Config, build, load_scene\n"
             "from ploc.viz.notebook import view\n\n"
             "REPOSITORY = ROOT.parent  # file names in the lesson read from the repository root")
    title, rest = _title_block(page)
    out = ["# %% [markdown]\n" + _markdown_comment(title), "# %%\n" + setup]
    pieces = _CELL.split(rest)  # markdown, cell number, markdown, ...
    for n, piece in enumerate(pieces):
        if n % 2:
            out.append("# %%\n" + cells[int(piece)])
        elif piece.strip():
            out.append("# %% [markdown]\n" + _markdown_comment(piece.strip("\n")))
    return "\n\n".join(part.rstrip("\n") for part in out) + "\n"


def _title_block(page: str) -> tuple[str, str]:
    """The page's first heading and the note after it; the rest."""
    head, _, rest = page.lstrip("\n").partition("\n\n")
    note, _, rest2 = rest.partition("\n\n")
    if note.startswith("> This notebook is generated"):
        return f"{head}\n\n{note}", rest2
    return head, rest


def _markdown_comment(text: str) -> str:
    return "\n".join(f"# {line}" if line else "#" for line in text.splitlines())


def notebook(lesson: Lesson):
    """The lesson as an nbformat notebook (jupytext reads the py:percent script)."""
    import jupytext

    nb = jupytext.reads(percent_script(lesson), fmt="py:percent")
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["jupytext"] = {"formats": "ipynb", "notebook_metadata_filter": "-all"}
    return nb


def write(out: Path, numbers=None) -> list[Path]:
    """DIR/NN_slug.ipynb for each lesson (all, or `numbers`); returns the paths written."""
    import nbformat

    from ploc.reference.io.files import atomic_path

    lessons = [get(n) for n in numbers] if numbers else list(LESSONS)
    written = []
    for lesson in lessons:
        path = Path(out) / f"{lesson.name}.ipynb"
        with atomic_path(path) as tmp:
            nbformat.write(notebook(lesson), str(tmp))
        written.append(path)
    return written
