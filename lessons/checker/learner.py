"""The learner's file: imported under the guards, its function found, its errors told on its own lines."""

from __future__ import annotations

import inspect
import traceback
from pathlib import Path

from ploc.lessons.checker.limits import LearnerExit, TimeLimit, guarded_import

PACKAGE_ROOT = Path(__file__).resolve().parents[2]


class Unusable(Exception):
    """The learner's file cannot be judged at all (the message says why and what to do)."""


def load(path: Path, number: int, function: str, template: str, seconds: float):
    """The learner's `function` from `path`, or Unusable."""
    from ploc.lessons import load_module

    try:
        module = guarded_import(lambda: load_module(path, f"learner_lesson_{number:02d}"), path.name, seconds)
    except (TimeLimit, LearnerExit, Exception) as e:  # the learner's file: any error is theirs to see
        raise Unusable(f"{path} could not be imported: {describe(e, path)}") from None
    found = getattr(module, function, None)
    if not callable(found):
        raise Unusable(f"{path} defines no function {function}(); the template {template} shows its signature")
    where = borrowed(found, path)
    if where:
        raise Unusable(f"{function}() in {path} is not written there: it is {where}. Write the step yourself "
                       f"(the template {template} says which helpers you may use)")
    return found


def describe(e: BaseException, path: Path) -> str:
    """The exception and the learner's own line that raised it (frames in other files are noise)."""
    frames = [f for f in traceback.extract_tb(e.__traceback__) if Path(f.filename).resolve() == path.resolve()]
    if isinstance(e, SyntaxError) and e.lineno:
        return f"SyntaxError at line {e.lineno}: {e.msg}"
    where = f" at line {frames[-1].lineno} ({frames[-1].line})" if frames else ""
    return f"{type(e).__name__}: {e}{where}"


def borrowed(function, path: Path) -> str | None:
    """Where `function` comes from when the learner's file only imported it from PLOC Lab itself."""
    target = getattr(function, "__wrapped__", function)
    try:
        source = Path(inspect.getsourcefile(target) or "").resolve()
    except TypeError:
        return None
    if source == path.resolve() or PACKAGE_ROOT not in source.parents:
        return None
    if (PACKAGE_ROOT / "lessons" / "solutions") in source.parents:
        return f"imported from the worked solution {source.relative_to(PACKAGE_ROOT)}"
    return f"{target.__module__}.{target.__name__}, imported from {source.relative_to(PACKAGE_ROOT)}"
