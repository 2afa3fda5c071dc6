"""The bytes of glTF buffers and the arrays of accessors: positions and indices only.

A buffer is the GLB binary chunk, a base64 `data:` URI (decoded strictly: a bad character is an
error, not skipped) or a file named by a relative URI. A URI is percent-decoded (glTF URIs are
RFC 3986 references), then must name a regular file inside the scene's folder: a URL scheme, an
absolute path, `..` or a link leading outside, a FIFO or a device is refused before it is read
(the file is opened non-blocking and checked with fstat, so nothing can be swapped in between).
Images are never opened: nothing here follows an image's URI.

Accessors are decoded as the specification says: the view's byteStride, sparse substitution
(indices strictly increasing, within the count), and integer positions (KHR_mesh_quantization):
normalized signed c as max(c / (2^(b-1) - 1), -1), unsigned c as c / (2^b - 1), non-normalized as
the integer's value.
"""

from __future__ import annotations

import base64
import binascii
import mmap
import os
import re
import stat
import urllib.parse
from pathlib import Path

import numpy as np

from ploc.reference.io.files import note_input
from ploc.reference.spec.errors import SceneError
from ploc.reference.tools.scenes.gltf_document import COMPONENT_BYTES, TYPE_COMPONENTS

COMPONENT_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
SCHEME = re.compile(r"[A-Za-z][A-Za-z0-9+.-]*:")


class Buffers:
    """A document's buffers, each read once, when an accessor first needs it."""

    def __init__(self, document: dict, source: str, folder: Path, glb_binary: bytes | None):
        self.document, self.source, self.folder, self.glb = document, source, folder, glb_binary
        self.loaded: dict[int, bytes] = {}

    def get(self, i: int):
        """Buffer i's bytes (a memoryview: of the GLB chunk, a decoded data URI or a mapped file)."""
        if i not in self.loaded:
            self.loaded[i] = self._read(i)
        return self.loaded[i]

    def _read(self, i: int):
        buffer = self.document["buffers"][i]
        length, uri = buffer["byteLength"], buffer.get("uri")
        where = f"{self.source}: glTF buffer {i}"
        if uri is None:
            if self.glb is None or i != 0:
                raise SceneError(f"{where} has no 'uri' and is not the GLB binary chunk")
            return memoryview(self.glb)[:length]
        if uri.startswith("data:"):
            header, comma, payload = uri.partition(",")
            if not comma or not header.endswith(";base64"):
                raise SceneError(f"{where}: a data URI of a buffer must be base64 ('data:...;base64,...')")
            try:
                data = base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError) as error:
                raise SceneError(f"{where}: invalid base64 in its data URI ({error})") from None
        else:
            data = read_relative(uri, self.folder, f"{where} URI {uri!r}", length)
        if len(data) < length:
            raise SceneError(f"{where} declares {length} bytes but holds {len(data)}")
        return memoryview(data)[:length]


def read_relative(uri: str, folder: Path, where: str, length: int):
    """The first `length` bytes, mapped read-only, of the regular file a relative URI names inside `folder`."""
    if SCHEME.match(uri):
        raise SceneError(f"{where}: only a relative file name inside the scene's folder is read, not a URL")
    try:
        name = urllib.parse.unquote(uri, errors="strict")
    except UnicodeDecodeError:
        raise SceneError(f"{where}: its percent-encoding is not UTF-8") from None
    if not name or "\0" in name or name.startswith("/"):
        raise SceneError(f"{where}: not a relative file name")
    try:
        base = folder.resolve()
        path = (base / name).resolve()
    except (OSError, RuntimeError) as error:
        raise SceneError(f"{where}: cannot resolve ({error})") from None
    if not path.is_relative_to(base) or path == base:
        raise SceneError(f"{where} reaches outside the scene's folder {str(base)!r}")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise SceneError(f"{where}: file {str(path)!r} not found") from None
    except OSError as error:
        raise SceneError(f"{where}: cannot open {str(path)!r} ({error.strerror or error})") from None
    with os.fdopen(fd, "rb"):  # closes fd on every path; the map keeps its own reference to the file
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise SceneError(f"{where}: {str(path)!r} is not a regular file (a FIFO, socket or device is never read)")
        if st.st_size < length:
            raise SceneError(f"{where}: {str(path)!r} has {st.st_size} bytes, the document declares {length}")
        note_input(path)
        if length == 0:
            return b""
        # Mapped, not read: an accessor touches only the pages it uses, so a large buffer file of
        # which the meshes use little (images packed beside them) costs what the meshes use.
        return mmap.mmap(fd, length, access=mmap.ACCESS_READ)


def accessor_array(document: dict, buffers: Buffers, i: int, source: str) -> np.ndarray:
    """(count, components) array of accessor i, in its component type, sparse values applied."""
    accessor = document["accessors"][i]
    component, components = accessor["componentType"], TYPE_COMPONENTS[accessor["type"]]
    size, dtype, count = COMPONENT_BYTES[component], np.dtype(COMPONENT_DTYPES[component]), accessor["count"]
    if "bufferView" in accessor:
        view = document["bufferViews"][accessor["bufferView"]]
        data = buffers.get(view["buffer"])
        start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
        stride = view.get("byteStride", size * components)
        array = np.ndarray((count, components), dtype, buffer=data, offset=start, strides=(stride, size)).copy() \
            if count else np.zeros((0, components), dtype)
    else:
        array = np.zeros((count, components), dtype)
    if "sparse" in accessor:
        sparse = accessor["sparse"]
        n = sparse["count"]
        rows = _packed(document, buffers, sparse["indices"], np.dtype(COMPONENT_DTYPES[sparse["indices"]["componentType"]]), n)
        if (rows >= count).any() or (np.diff(rows.astype(np.int64)) <= 0).any():
            raise SceneError(f"{source}: glTF accessor {i} sparse indices are not strictly increasing below {count}")
        array[rows.astype(np.int64)] = _packed(document, buffers, sparse["values"], dtype, n * components).reshape(n, components)
    return array


def _packed(document: dict, buffers: Buffers, part: dict, dtype: np.dtype, n: int) -> np.ndarray:
    view = document["bufferViews"][part["bufferView"]]
    data = buffers.get(view["buffer"])
    return np.frombuffer(data, dtype, count=n, offset=view.get("byteOffset", 0) + part.get("byteOffset", 0))


def positions(document: dict, buffers: Buffers, i: int, where: str, source: str) -> np.ndarray:
    """float64 (count, 3) positions of accessor i: floats, or integers dequantized."""
    accessor = document["accessors"][i]
    if accessor["type"] != "VEC3":
        raise SceneError(f"{source}: glTF {where} POSITION accessor {i} is {accessor['type']}, not VEC3")
    values = accessor_array(document, buffers, i, source)
    component = accessor["componentType"]
    if component == 5126:
        return values.astype(np.float64)
    if component == 5125:
        raise SceneError(f"{source}: glTF {where} POSITION accessor {i} is UNSIGNED_INT, which no glTF "
                         f"position may be")
    values = values.astype(np.float64)
    if accessor.get("normalized", False) is True:
        bits = 8 * COMPONENT_BYTES[component]
        if np.dtype(COMPONENT_DTYPES[component]).kind == "i":
            return np.maximum(values / (2 ** (bits - 1) - 1), -1.0)
        return values / (2 ** bits - 1)
    return values


def indices(document: dict, buffers: Buffers, i: int, vertex_count: int, where: str, source: str) -> np.ndarray:
    """int64 vertex indices of accessor i, each checked below `vertex_count`."""
    accessor = document["accessors"][i]
    if accessor["type"] != "SCALAR" or accessor["componentType"] not in (5121, 5123, 5125) \
            or accessor.get("normalized", False):
        raise SceneError(f"{source}: glTF {where} indices accessor {i} is not SCALAR unsigned integers")
    values = accessor_array(document, buffers, i, source).reshape(-1).astype(np.int64)
    if len(values) and values.max() >= vertex_count:
        k = int(np.argmax(values >= vertex_count))
        raise SceneError(f"{source}: glTF {where} index {k} is {int(values[k])}, past its {vertex_count} vertices")
    return values
