"""MkDocs hooks of the PLOC Lab site: pages and code made from the repository at build time.

- The lessons: every `lessons/lessonNN_slug/lesson.md` becomes the page `lessons/NN_slug.md`, read from
  its own file, so the page and the lesson folder are one text.
- Directives, each an HTML comment on a line of its own, replaced before Markdown runs:

      <!-- ploc:source PATH SYMBOL -->   the source of SYMBOL in PATH, cut from the real file:
                                         a Python function or class (by the ast), or a C, C++,
                                         CUDA or GLSL function or struct (by brace matching);
                                         SYMBOL `-` includes the whole file
      <!-- ploc:cli -->                  the command-line reference, from reference.cli.main.parser()
      <!-- ploc:executions -->           the table of registered executions (ploc.reference.tools.executions)
      <!-- ploc:lessons -->              the table of lessons and exercises (ploc.lessons.LESSONS)
      <!-- ploc:api PACKAGE [LEVEL] -->  a mkdocstrings block for every module of PACKAGE, each
                                         under a heading of LEVEL (default 2: ##)
      <!-- ploc:stepper NAME -->         the stepper NAME that docs/tools/generate.py drew
                                         (docs/tools/stepper.py), its frame paths made relative
                                         to the page, wherever the page sits: a lesson.md read
                                         on its own shows a comment, not a snippet path

  A directive that names a missing file or symbol fails the build (PluginError), so code shown
  in the docs cannot drift from the code the tests run. (Sections of files we own use
  pymdownx.snippets instead: `--8<-- "path:section"`.)
- Pages the nav of mkdocs.yml does not list (e.g. a new docs/benchmarks-*.md) are added to its
  Benchmarks or Design section, so every page is reachable.
- Before building, it checks that the docs build step (docs/tools/generate.py) has run, and says
  how to run it if not.
"""

from __future__ import annotations

import argparse
import ast
import pkgutil
import re
import sys
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DIRECTIVE = re.compile(r"^(?P<indent>[ \t]*)<!-- ploc:(?P<name>[a-z]+)(?P<args>(?: +\S+)*) -->$", re.MULTILINE)
# A lesson page read on its own (lessons/NN/lesson.md in an editor or on a forge) says how to read
# it; the site, where everything is filled in, drops that note.
STANDALONE = re.compile(r"^<!-- standalone -->\n.*?^<!-- /standalone -->\n", re.MULTILINE | re.DOTALL)
LANGUAGES = {".py": "python", ".h": "cpp", ".hpp": "cpp", ".cpp": "cpp", ".cc": "cpp", ".cu": "cuda",
             ".cuh": "cuda", ".comp": "glsl", ".glsl": "glsl", ".rs": "rust", ".toml": "toml", ".mk": "makefile"}
GENERATED_STAMP = Path("generated") / "STAMP"

# mkdocstrings (griffe) reads the sources from folders, and `ploc` exists only as the editable
# install's import hook (ploc.reference -> reference/, ...): a folder ploc/ of links to the real
# folders, made here when mkdocs loads this file, is what mkdocs.yml's handler `paths` names.
API_PATHS = ROOT / "build" / "docs-api"
PACKAGES = {"reference": "reference", "gpu": "gpu", "viz": "viz", "lessons": "lessons"}


def link_packages(folder: Path = API_PATHS) -> Path:
    ploc = folder / "ploc"
    ploc.mkdir(parents=True, exist_ok=True)
    for name, target in PACKAGES.items():
        link = ploc / name
        if not link.is_symlink() or link.resolve() != (ROOT / target).resolve():
            if link.is_symlink() or link.exists():
                link.unlink()
            link.symlink_to(ROOT / target, target_is_directory=True)
    return folder


link_packages()


def on_pre_build(config, **kwargs) -> None:
    stamp = Path(config["docs_dir"]) / GENERATED_STAMP
    if not stamp.exists():
        raise PluginError(f"{stamp} is missing: run the docs build step first "
                          "(`make docs-build`, or .venv/bin/python docs/tools/generate.py)")


def on_files(files, config, **kwargs):
    from ploc.lessons import LESSONS

    for lesson in LESSONS:
        if not lesson.page.is_file():
            raise PluginError(f"lesson {lesson.number} has no page: {lesson.page} is missing")
        files.append(File.generated(config, f"lessons/{lesson.name}.md", abs_src_path=str(lesson.page)))
    lesson_figures(files, config)
    adopt_pages(files, config)
    return files


def lesson_figures(files, config) -> None:
    """Figures a lesson's code draws itself (a `figures(folder)` function in its code.py, e.g. lesson
    9's ray-traced heatmaps), made at build time into generated/lessons/ of the site."""
    from ploc import lessons

    folder = ROOT / "build" / "docs-figures"  # build/ is ignored by git; rewritten on every build
    for lesson in lessons.LESSONS:
        code = lessons.load_code(lesson.number)
        if not hasattr(code, "figures"):
            continue
        for path in code.figures(folder):
            uri = f"generated/lessons/{path.name}"
            stale = files.get_file_from_path(uri)  # one left in docs/generated/ by an earlier build
            if stale is not None:
                files.remove(stale)
            files.append(File.generated(config, uri, abs_src_path=str(path)))


def adopt_pages(files, config) -> None:
    """Give every page that mkdocs.yml's nav does not list a place in it, so pages other engineers
    add (docs/benchmarks-*.md, design notes) are reachable without editing the nav: a
    `benchmarks-*.md` goes into the Benchmarks section, any other page into Design."""
    listed = set(nav_pages(config["nav"]))
    orphans = sorted(f.src_uri for f in files if f.is_documentation_page() and f.src_uri not in listed)
    for uri in orphans:
        section = "Benchmarks" if Path(uri).name.startswith("benchmarks") else "Design"
        entries = next((item[section] for item in config["nav"] if isinstance(item, dict) and section in item), None)
        if not isinstance(entries, list):
            raise PluginError(f"mkdocs.yml: the nav needs a section {section!r} (a list) to hold {uri}")
        entries.append(uri)


def nav_pages(nav):
    for item in nav:
        if isinstance(item, str):
            yield item
        elif isinstance(item, dict):
            for value in item.values():
                yield from ([value] if isinstance(value, str) else nav_pages(value))


def on_page_markdown(markdown: str, page, config, files, **kwargs) -> str:
    def replace(match: re.Match) -> str:
        name, args, indent = match["name"], match["args"].split(), match["indent"]
        try:
            text = stepper_directive(page.file.src_uri, *args) if name == "stepper" else DIRECTIVES[name](*args)
            # Indented (inside an admonition or a collapsed "solution" block): indent every line.
            return "\n".join(indent + line if line else line for line in text.split("\n"))
        except KeyError:
            raise PluginError(f"{page.file.src_uri}: unknown directive ploc:{name}") from None
        except (OSError, LookupError, SyntaxError, TypeError, ValueError) as e:
            raise PluginError(f"{page.file.src_uri}: {match[0]}: {e}") from None

    return DIRECTIVE.sub(replace, STANDALONE.sub("", markdown))


# ---------------------------------------------------------------------------------------------
# ploc:source

def source_directive(path: str, symbol: str) -> str:
    file = ROOT / path
    if not file.is_file():
        raise FileNotFoundError(f"{path} does not exist")
    text = file.read_text()
    language = LANGUAGES.get(file.suffix, "text")
    code = text.rstrip("\n") if symbol == "-" else (
        python_symbol(text, symbol, path) if language == "python" else brace_symbol(text, symbol, path))
    title = path if symbol == "-" else f"{path}: {symbol}"
    fence = "````" if "```" in code else "```"
    return f'{fence}{language} title="{title}"\n{code}\n{fence}'


def python_symbol(text: str, symbol: str, path: str) -> str:
    """A function, class or method (`Class.method`) with its decorators and comments above it."""
    tree = ast.parse(text)
    body, node = tree.body, None
    for part in symbol.split("."):
        node = next((n for n in body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                     and n.name == part), None)
        if node is None:
            raise LookupError(f"{path} defines no {symbol}")
        body = node.body
    lines = text.splitlines()
    start = min([node.lineno] + [d.lineno for d in node.decorator_list]) - 1
    while start > 0 and lines[start - 1].strip().startswith("#") and "--8<--" not in lines[start - 1]:
        start -= 1
    return dedent(lines[start:node.end_lineno])


def brace_symbol(text: str, symbol: str, path: str) -> str:
    """A C-family function or struct named `symbol`: its definition up to the matching brace,
    with the comment lines and template line just above it."""
    lines = text.splitlines()
    name = re.compile(rf"(?:\b(?:struct|class)\s+{re.escape(symbol)}\b|\b{re.escape(symbol)}\s*\()")
    for i, line in enumerate(lines):
        if not name.search(line) or line.lstrip().startswith(("//", "*", "#")):
            continue
        rest = "\n".join(lines[i:])
        brace, semicolon = rest.find("{"), rest.find(";")
        if brace < 0 or (0 <= semicolon < brace):
            continue  # a declaration or a call, not the definition
        depth, end = 0, None
        for j, ch in enumerate(rest[brace:], start=brace):
            depth += {"{": 1, "}": -1}.get(ch, 0)
            if depth == 0:
                end = j
                break
        if end is None:
            raise SyntaxError(f"{path}: unbalanced braces after {symbol}")
        last = i + rest[:end].count("\n")
        start = i
        while start > 0 and (lines[start - 1].lstrip().startswith(("//", "template", "__global__", "PLOC_"))):
            start -= 1
        return dedent(lines[start:last + 1])
    raise LookupError(f"{path} defines no function or struct {symbol}")


def dedent(lines: list[str]) -> str:
    import textwrap

    return textwrap.dedent("\n".join(lines)).strip("\n")


# ---------------------------------------------------------------------------------------------
# ploc:cli

def cli_directive() -> str:
    from ploc.reference.cli.main import parser

    out = ["Generated from `reference.cli.main.parser()` when the site is built; `ploc COMMAND --help` "
           "prints the same.", ""]
    top = parser()
    out += ["```text", top.format_usage().strip(), "```", ""]
    for name, sub, summary in subcommands(top):
        out += command_section(f"ploc {name}", sub, summary, level=2)
    return "\n".join(out)


def subcommands(p: argparse.ArgumentParser):
    for action in p._actions:  # argparse keeps subparsers here; there is no public accessor
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield name, sub, helps.get(name) or ""


def command_section(title: str, p: argparse.ArgumentParser, summary: str, level: int) -> list[str]:
    out = [f"{'#' * level} `{title}`", ""]
    if summary:
        out += [escape(summary[0].upper() + summary[1:]) + ".", ""]
    out += ["```text", p.format_usage().strip(), "```", ""]
    rows = []
    for a in p._actions:
        if isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        names = ", ".join(f"`{o}`" for o in a.option_strings) or f"`{a.dest}`"
        if a.option_strings and a.nargs != 0:
            names += f" `{a.metavar or a.dest.upper()}`"
        details = [escape(a.help or "")]
        if a.choices:
            details.append("one of " + ", ".join(f"`{c}`" for c in a.choices))
        if a.option_strings and a.default not in (None, False, argparse.SUPPRESS) and a.nargs != 0:
            details.append(f"default `{a.default}`")
        if a.required and a.option_strings:
            details.append("required")
        rows.append(f"| {names} | {'; '.join(d for d in details if d)} |")
    if rows:
        out += ["| argument | meaning |", "|---|---|", *rows, ""]
    for name, sub, text in subcommands(p):
        out += command_section(f"{title} {name}", sub, text, level + 1)
    return out


def escape(text: str) -> str:
    return text.replace("|", "\\|").replace("<", "&lt;").replace(">", "&gt;")


# ---------------------------------------------------------------------------------------------
# ploc:executions, ploc:lessons, ploc:api

def executions_directive() -> str:
    from ploc.reference.tools import executions

    rows = ["| execution | kind | what it is | runs here? |", "|---|---|---|---|"]
    for name, e in executions.REGISTRY.items():
        reason = e.unavailable()
        here = "yes" if reason is None else f"no: {escape(reason)}"
        rows.append(f"| `{name}` | {getattr(e, 'kind', 'ploc')} | {escape(e.summary)} | {here} |")
    return "\n".join(rows)


def lessons_directive() -> str:
    from ploc.lessons import LESSONS

    rows = ["| # | lesson | exercise (`ploc lesson check N FILE`) |", "|---|---|---|"]
    for x in LESSONS:
        ex = "–" if x.exercise is None else f"`{x.exercise.function}()`: {escape(x.exercise.summary)}"
        rows.append(f"| {x.number} | [{x.title}]({x.name}.md) | {ex} |")
    return "\n".join(rows)


def api_directive(package: str, level: str = "2") -> str:
    """mkdocstrings blocks for every module of `package`, under headings of `level` (default ##)."""
    import importlib.util

    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise LookupError(f"no package {package}")
    folder = Path(list(spec.submodule_search_locations)[0])
    names = [package] + sorted(f"{package}.{m.name}" for m in pkgutil.iter_modules([str(folder)])
                               if not m.name.startswith("_"))
    blocks = []
    for name in names:
        path = folder / (name.split(".")[-1] + ".py") if name != package else folder / "__init__.py"
        if not path.exists() and not (folder / name.split(".")[-1] / "__init__.py").exists():
            continue
        blocks.append(f"{'#' * int(level)} `{name}`\n\n::: {name}\n    options:\n      show_root_heading: false\n"
                      "      show_root_toc_entry: false\n")
    return "\n".join(blocks)


# ---------------------------------------------------------------------------------------------
# ploc:stepper

STEPPERS = ROOT / "docs" / "generated" / "steppers"
FRAME_PATH = re.compile(r"\]\(generated/steppers/")


def stepper_directive(page_uri: str, name: str) -> str:
    """The snippet of stepper NAME (docs/tools/stepper.py), its frames' paths relative to the page:
    the `.top.txt` form (paths from docs/) with `../` once per folder the page sits in."""
    snippet = STEPPERS / f"{name}.top.txt"
    if not snippet.is_file():
        raise FileNotFoundError(f"no stepper {name}: {snippet.relative_to(ROOT)} is missing "
                                "(docs/tools/generate.py draws the steppers)")
    up = "../" * page_uri.count("/")
    return FRAME_PATH.sub(f"]({up}generated/steppers/", snippet.read_text().rstrip("\n"))


DIRECTIVES = {"source": source_directive, "cli": cli_directive, "executions": executions_directive,
              "lessons": lessons_directive, "api": api_directive,
              "stepper": stepper_directive}
