"""Scene input: the data model every execution starts from, and the loaders that fill it.

A `Scene` is a name and one validated float32 array of primitives: (N, 3, 3) triangles or
(N, 2, 3) axis-aligned boxes (lo, hi). Builders see only `scene.boxes` (and centroids computed
from them), never the file the scene came from. `load_scene` accepts a built-in spec
(`builtin:city`, `builtin:random:n=5000,seed=2`) or a file path (.npy, .obj, .ply, .stl, .glb,
.gltf). Every path into a Scene goes through `check_primitives`, so bad input stops here with a
SceneError naming the file and the line or primitive, and never reaches a builder.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from reference.errors import SceneError
from reference.scenes.builtin import builtin_names, describe_builtins, is_builtin_spec, make_builtin
from reference.scenes.files import SUPPORTED_EXTENSIONS, read_scene_file
from reference.scenes.validate import BOXES, TRIANGLES, check_primitives

__all__ = [
    "DEFAULT_SCENE", "SUPPORTED_EXTENSIONS", "Scene", "SceneError", "builtin_names",
    "check_primitives", "describe_builtins", "load_scene", "shared_scene_path", "shared_scene_paths",
    "shared_scenes_dir",
]

DEFAULT_SCENE = "builtin:city"
REPO_ROOT = Path(__file__).resolve().parents[2]


# eq=False: identity equality and hashing, since comparing arrays elementwise has no single truth.
@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene. Constructing one validates `primitives` (raising SceneError)."""

    name: str  # "builtin:city", or the file path as given
    primitives: np.ndarray  # float32, C-contiguous, read-only: (N, 3, 3) or (N, 2, 3)

    def __post_init__(self) -> None:
        # The canonical copy is read-only, so no execution can change a scene another one uses.
        canonical = check_primitives(self.primitives, self.name)
        canonical.flags.writeable = False
        object.__setattr__(self, "primitives", canonical)

    @property
    def kind(self) -> str:
        """'triangles' or 'boxes'."""
        return TRIANGLES if self.primitives.shape[1] == 3 else BOXES

    @cached_property
    def boxes(self) -> np.ndarray:
        """(N, 2, 3) float32 bounds: lo = min over the vertices, hi = max (exact in float32)."""
        if self.kind == BOXES:
            return self.primitives
        bounds = np.stack([self.primitives.min(axis=1), self.primitives.max(axis=1)], axis=1)
        bounds.flags.writeable = False
        return bounds

    def __len__(self) -> int:
        return self.primitives.shape[0]

    def __repr__(self) -> str:
        return f"Scene({self.name!r}, {len(self)} {self.kind})"


SHARED_PREFIX = "shared:"


def load_scene(spec: str | os.PathLike) -> Scene:
    """Load `builtin:NAME[:key=value,...]`, `shared:NAME` (a scene of ../shared/scenes) or a scene
    file; raises SceneError on bad input."""
    if is_builtin_spec(spec):
        return Scene(spec, make_builtin(spec))
    if isinstance(spec, str) and spec.startswith(SHARED_PREFIX):
        return Scene(spec, read_scene_file(shared_scene_path(spec[len(SHARED_PREFIX):])))
    return Scene(os.fspath(spec), read_scene_file(spec))


def shared_scene_path(name: str) -> Path:
    """The file of shared scene `name` (e.g. "bunny"); SceneError naming what exists if absent."""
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
