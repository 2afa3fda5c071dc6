"""Every path and module that a comment, a docstring or a page names exists in this repository.

A user's clone is all there is: a comment pointing at a design document outside the tree, at a
file that moved, or at a module that was renamed sends the reader nowhere. This scans every
tracked source and documentation file for repository paths (`reference/spec/config.py`,
`docs/design.md`, `gpu/gl/shaders/`) and for `ploc.` module names, and fails naming the file, the
line and what it names. A path may be written relative to the repository, to the naming file's
folder, or (in the site's pages and mkdocs.yml) to docs/.
"""

from __future__ import annotations

import ast
import io
import re
import subprocess
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCANNED = {".py", ".md", ".rs", ".h", ".cuh", ".inl", ".cpp", ".cu", ".glsl", ".comp", ".sh", ".toml",
           ".yml", ".yaml", ".mk", ".txt", ".js", ".css"}
TOP = ("reference", "gpu", "viz", "lessons", "tests", "docs", ".ci")
# A repository path: a top-level folder, then path characters, ending in a name character or "/".
PATH = re.compile(r"(?<![\w./$~-])((?:%s)/[\w./-]*[\w/])" % "|".join(re.escape(t) for t in TOP))
MODULE = re.compile(r"(?<![\w.])(ploc\.(?:reference|gpu|viz|lessons)(?:\.\w+)*)")
# Folders that builds and runs create (never tracked); a path into them names an output.
OUTPUTS = ("build/", "target/", "out/", "site/", ".venv/", "docs/generated")
PACKAGES = {"ploc.reference": "reference", "ploc.gpu": "gpu", "ploc.viz": "viz", "ploc.lessons": "lessons"}


def tracked_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [ROOT / name for name in out
            if (Path(name).suffix in SCANNED or Path(name).name == "Makefile") and (ROOT / name).is_file()]


COMMENT_MARKERS = {".rs": ("//",), ".h": ("//", "/*", "*"), ".cuh": ("//", "/*", "*"), ".inl": ("//", "/*", "*"),
                   ".cpp": ("//", "/*", "*"), ".cu": ("//", "/*", "*"), ".glsl": ("//", "/*", "*"),
                   ".comp": ("//", "/*", "*"), ".js": ("//", "/*", "*"), ".css": ("/*", "*"), ".sh": ("#",),
                   ".mk": ("#",), ".toml": ("#",), ".yml": ("#",), ".yaml": ("#",), "Makefile": ("#",)}


def prose_lines(file: Path, text: str) -> list[tuple[int, str]]:
    """(line number, text) of what a reader reads as prose: every line of a page; the comments and
    docstrings of code (the strings a program uses are its business, and tests make up paths)."""
    if file.suffix in (".md", ".txt"):
        return list(enumerate(text.splitlines(), 1))
    if file.suffix == ".py":
        found = []
        try:
            for token in tokenize.generate_tokens(io.StringIO(text).readline):
                if token.type == tokenize.COMMENT:
                    found.append((token.start[0], token.string))
            tree = ast.parse(text)
        except (SyntaxError, tokenize.TokenError):
            return list(enumerate(text.splitlines(), 1))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node, clean=False)
                if doc and node.body:
                    first = node.body[0].lineno
                    found += [(first + i, line) for i, line in enumerate(doc.splitlines())]
        return found
    markers = COMMENT_MARKERS.get(file.suffix) or COMMENT_MARKERS.get(file.name, ())
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        for marker in markers:
            at = line.find(marker)
            if at >= 0 and (at == 0 or line[:at].strip() == "" or line[at - 1] == " "):
                found.append((number, line[at:]))
                break
    return found


def crate_root(file: Path) -> Path:
    for folder in file.parents:
        if (folder / "Cargo.toml").is_file():
            return folder
    return file.parent


def path_exists(named: str, source: Path) -> bool:
    if not named.endswith("/") and "." not in named.rpartition("/")[2]:
        return True  # "tests/ray" in a table header, "docs/benchmarks-*": not a file's name
    if named.endswith(".html"):
        return True  # a page of the built site
    named = named.rstrip("./")
    if any(part in named for part in ("NAME", "XX", "NN")):
        return True  # a pattern or a template, not a path
    if any(named.startswith(o) or f"/{o}" in named for o in OUTPUTS):
        return True
    page = re.fullmatch(r"(?:docs/)?lessons/(\d\d_\w+)\.md", named)
    if page and (ROOT / "lessons" / f"lesson{page.group(1)}" / "lesson.md").is_file():
        return True  # a lesson's page, made from its folder when the site is built (docs/tools/hooks.py)
    candidates = [named]
    head, _, tail = named.rpartition("/")
    if "." in tail:  # tests/helpers.assert_same_run: a module and a name in it
        candidates.append(f"{head}/{tail.split('.', 1)[0]}.py")
    bases = (ROOT, source.parent, ROOT / "docs", crate_root(source))
    return any((base / c).exists() for base in bases for c in candidates)


def module_exists(name: str) -> bool:
    """`ploc.a.b[.attribute]`: the longest prefix that is a module or package exists, and at most one
    name (a function, class or constant defined in that module) follows it."""
    if "NN" in name or "NAME" in name:
        return True  # a template
    parts = name.split(".")
    for top, folder in PACKAGES.items():
        if name == top or name.startswith(top + "."):
            base, rest = ROOT / folder, parts[2:]
            break
    else:
        return name in ("ploc",)
    path, depth = base, 0
    for part in rest:
        if (path / part).is_dir() and (path / part / "__init__.py").is_file():
            path, depth = path / part, depth + 1
        elif (path / f"{part}.py").is_file():
            path, depth = path / f"{part}.py", depth + 1
            break
        else:
            break
    tail = rest[depth:]
    if not tail:
        return True
    if len(tail) > 1 and path.suffix != ".py":
        return False
    source = path.read_text() if path.suffix == ".py" else (path / "__init__.py").read_text()
    return re.search(rf"(^|\n)\s*(def|class)\s+{re.escape(tail[0])}\b|(^|\n){re.escape(tail[0])}\s*[:=]"
                     rf"|\b{re.escape(tail[0])}\b", source) is not None


def test_every_named_path_and_module_exists():
    missing = []
    for file in tracked_files():
        if file.resolve() == Path(__file__).resolve():
            continue
        try:
            text = file.read_text()
        except UnicodeDecodeError:
            continue
        for number, line in prose_lines(file, text):
            for match in PATH.finditer(line):
                if line[match.end():match.end() + 1] in ("*", "{", "<", "$"):
                    continue  # a pattern or a template, not a path
                if not path_exists(match.group(1), file):
                    missing.append(f"{file.relative_to(ROOT)}:{number}: names {match.group(1)}")
            for match in MODULE.finditer(line):
                if not module_exists(match.group(1).rstrip(".")):
                    missing.append(f"{file.relative_to(ROOT)}:{number}: names module {match.group(1)}")
    assert not missing, f"{len(missing)} names point nowhere:\n" + "\n".join(missing[:80])


HISTORY = re.compile(r"\b(before-state|after-state|previous session|this session|last session|issue #?\d+|"
                     r"work item|TODO\(session)", re.IGNORECASE)


def test_no_comment_cites_history_or_work_items():
    """Comments and pages explain the code as it is; what changed and when belongs to git."""
    cited = []
    for file in tracked_files():
        if file.resolve() == Path(__file__).resolve() or file.suffix == ".md" and "benchmarks" in file.name:
            continue
        try:
            text = file.read_text()
        except UnicodeDecodeError:
            continue
        for number, line in prose_lines(file, text):
            if HISTORY.search(line):
                cited.append(f"{file.relative_to(ROOT)}:{number}: {line.strip()[:100]}")
    assert not cited, "\n".join(cited[:60])
