"""The scene loaders: built-in procedural scenes, shared meshes and files, each into a `Scene`.

The `Scene` itself (the data model) and `check_primitives` (the boundary every array passes)
live in the specification layer, ploc.reference.spec.scene. `load_scene` accepts a built-in spec
(`builtin:city`, `builtin:random:n=5000,seed=2`) or a file path (.npy, .obj, .ply, .stl, .glb,
.gltf). Every path into a Scene goes through `check_primitives`, so bad input stops here with a
SceneError naming the file and the line or primitive, and never reaches a builder.
"""

from __future__ import annotations

import os
import re
from pathlib import Path


from ploc.reference.io.limits import MAX_PRIMITIVES
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes.builtin import builtin_names, describe_builtins, is_builtin_spec, make_builtin
from ploc.reference.tools.scenes.files import SUPPORTED_EXTENSIONS, read_scene_file
from ploc.reference.spec.scene import Scene, check_primitives

__all__ = [
    "DEFAULT_SCENE", "SUPPORTED_EXTENSIONS", "Scene", "SceneError", "builtin_names",
    "check_primitives", "describe_builtins", "load_scene", "shared_scene_path", "shared_scene_paths",
    "shared_scenes_dir",
]

DEFAULT_SCENE = "builtin:city"
REPO_ROOT = Path(__file__).resolve().parents[3]


SHARED_PREFIX = "shared:"
SHARED_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]{0,200}")


def load_scene(spec: str | os.PathLike) -> Scene:
    """Load `builtin:NAME[:key=value,...]`, `shared:NAME` (a scene of ../shared/scenes) or a scene
    file; raises SceneError on bad input."""
    if is_builtin_spec(spec):
        name, primitives = spec, make_builtin(spec)
    elif isinstance(spec, str) and spec.startswith(SHARED_PREFIX):
        name, primitives = spec, read_scene_file(shared_scene_path(spec[len(SHARED_PREFIX):]))
    else:
        name, primitives = os.fspath(spec), read_scene_file(spec)
    # Every path into a scene, whatever its reader checked already (the spec does no I/O and
    # knows no limits, so the boundary is here).
    MAX_PRIMITIVES.check(len(primitives), name, "primitive count", SceneError)
    return Scene(name, primitives)


def shared_scene_path(name: str) -> Path:
    """The file of shared scene `name` (e.g. "bunny"); SceneError naming what exists if absent."""
    # A name, not a path: `shared:../x` or `shared:/etc/x` would read outside the shared folder.
    if not SHARED_NAME.fullmatch(name):
        raise SceneError(f"{SHARED_PREFIX}{name}: a shared scene is named by letters, digits, '_', '-' and '.' "
                         f"(no folders; see `ploc scenes`)")
    folder = shared_scenes_dir()
    if folder is None:
        raise SceneError(f"{SHARED_PREFIX}{name}: no shared scenes folder (../shared/scenes or $PLOC_SHARED_SCENES)")
    path = folder / f"{name}.npy"
    if not path.is_file():
        known = ", ".join(p.stem for p in shared_scene_paths()) or "none"
        raise SceneError(f"{SHARED_PREFIX}{name}: not in {folder} (shared scenes: {known})")
    return path


def shared_scenes_dir() -> Path | None:
    """$PLOC_SHARED_SCENES if set, else <repo root>/../shared/scenes; None if it does not exist."""
    configured = os.environ.get("PLOC_SHARED_SCENES")
    folder = Path(configured) if configured else REPO_ROOT.parent / "shared" / "scenes"
    return folder if folder.is_dir() else None


def shared_scene_paths() -> list[Path]:
    """The shared scenes' .npy files, sorted by name ([] when the folder is absent)."""
    folder = shared_scenes_dir()
    return sorted(folder.glob("*.npy")) if folder is not None else []
