"""Scene files: each format by its own strict reader, one module each, geometry only.

`read_scene_file` turns a file into a float32 (N, 3, 3) or (N, 2, 3) array; the `Scene`
constructor then validates it (spec/scene.py). The readers' job is the part validation cannot
do: say WHERE in the file the problem is. Bad input never gives a traceback or a hang:

- only regular files are opened (a FIFO or a device would block or stream forever), and only the
  file named (a glTF's buffers are the one exception, resolved inside the scene's folder);
- what a header or document claims (.npy shapes, binary STL and PLY counts, GLB chunks, glTF
  accessors) is checked against the file size and the declared limits (io/limits.py) before
  anything is allocated; text formats are read line by line, each line within its limit;
- nothing a BVH does not use is read: no material, texture or image file is opened or decoded;
- every reader is strict on every file: a malformed line, index or value is an error naming the
  line (text formats) or the primitive (binary ones), never a silently different scene.

    npy.py    .npy arrays (numpy's header parser, no pickle)
    obj.py    Wavefront OBJ (our reader: no library reads it strictly)
    ply.py    PLY, ASCII and binary (plyfile)
    stl.py    STL, ASCII and binary (our reader: the format is 50 bytes a triangle, or 7 lines)
    gltf.py   glTF 2.0 and GLB (json and numpy; gltf_document.py checks, gltf_buffers.py decodes)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ploc.reference.io.files import regular_input
from ploc.reference.spec.errors import SceneError

MESH_TYPES = {".obj": "obj", ".ply": "ply", ".stl": "stl", ".glb": "glb", ".gltf": "gltf"}
SUPPORTED_EXTENSIONS = tuple(sorted([".npy", *MESH_TYPES]))


def read_scene_file(path: str | os.PathLike) -> np.ndarray:
    """Read a scene file into a float32 primitive array (not yet validated: Scene does that)."""
    source = os.fspath(path)
    file = Path(source)
    if source == "":
        raise SceneError("'': empty scene name (give builtin:NAME, shared:NAME or a file)")
    if not file.exists():
        hint = " (built-in scenes are written builtin:NAME)" if ":" in source else ""
        raise SceneError(f"{source}: file not found{hint}")
    regular_input(file, SceneError, "scene file")
    extension = file.suffix.lower()
    if extension != ".npy" and extension not in MESH_TYPES:
        supported = ", ".join(SUPPORTED_EXTENSIONS)
        raise SceneError(f"{source}: unsupported file type {extension or '(none)'!r}; "
                         f"supported: {supported}")
    try:
        if file.stat().st_size == 0:
            raise SceneError(f"{source}: empty file")
        return _reader(extension)(file, source)
    except OSError as error:
        raise SceneError(f"{source}: cannot read file ({error.strerror or error})") from error
    except MemoryError:
        raise SceneError(f"{source}: out of memory reading the file (lower the limits: docs/limits.md)") from None


def _reader(extension: str):
    # Imported on use: a .npy scene does not pay for the mesh readers (plyfile and the rest).
    if extension == ".npy":
        from ploc.reference.tools.scenes.npy import read_npy
        return read_npy
    if extension == ".obj":
        from ploc.reference.tools.scenes.mesh import to_float32
        from ploc.reference.tools.scenes.obj import read_obj
        return lambda file, source: to_float32(read_obj(file, source), source)
    if extension == ".ply":
        from ploc.reference.tools.scenes.ply import read_ply
        return read_ply
    if extension == ".stl":
        from ploc.reference.tools.scenes.stl import read_stl
        return read_stl
    from ploc.reference.tools.scenes.gltf import read_glb, read_gltf
    return read_glb if extension == ".glb" else read_gltf
