"""Compare two traces (or two builds) to the first step, iteration and cluster where they diverge.

The walk follows the pipeline, so the first difference reported is the earliest cause: the
normalised frame, the Morton codes, the sort, then for each iteration the cluster array, the
nearest-neighbour search, the merges (with the new nodes' boxes and children) and the compaction,
then the collapse and the final BVH. After the walk, every array of the two traces is compared
whole, bit for bit (dtype, shape and every element: the nodes the walk does not visit, the
offsets, any array a later format adds), then every meta entry, so "identical" means identical.

Two things are not compared, by design: the meta entries that say who wrote the trace rather than
what was computed (`execution`, `created_by`; comparing a CUDA trace with the reference is the
point), and an optional array that only one trace carries (`scene/triangles`, the input kept for
3D views: present in both, it must agree).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ploc.reference.spec.trace import COLLAPSE_FIELDS, ITERATION_FIELDS, STEP_OF, Trace

# A divergence names the step that computed the differing value (steps.py's vocabulary, as in the
# trace's STEP_OF), or one of the places around the steps: "input" (config, primitives, the scene),
# "bvh" (the final tree), "meta" and "arrays" (an entry or array no step owns).
PLACES = ("input", "bvh", "meta", "arrays")
STEP_OF_FIELD = {f: STEP_OF[f"iterations/{f}"] for f in ITERATION_FIELDS}
# Meta entries naming the writer, not the run; `arrays` is the listing write_archive derives.
META_NOT_COMPARED = ("execution", "created_by", "arrays")
OPTIONAL_ARRAYS = ("scene/triangles",)
STEP_OF_GROUP = {"bvh": "bvh", "scene": "input"}  # arrays outside STEP_OF


@dataclass(frozen=True)
class Divergence:
    step: str
    field: str
    index: int | None = None       # cluster slot, node, primitive or sorted position
    iteration: int | None = None
    a: object = None
    b: object = None
    what: str = "cluster"
    array: str | None = None       # the trace array (or "meta/KEY") holding the first difference
    element: int | None = None     # its row in that array

    def __str__(self) -> str:
        where = [f"step {self.step}"]
        if self.iteration is not None:
            where.insert(0, f"iteration {self.iteration}")
        if self.index is not None:
            where.append(f"{self.what} {self.index}")
        return f"first divergence at {', '.join(where)}: {self.field} is {self.a!r} in A, {self.b!r} in B"

    @property
    def location(self) -> str:
        """Where the difference sits in the file: 'nodes/left[12]', or 'meta/digest'."""
        if self.array is None:
            return ""
        return self.array if self.element is None else f"{self.array}[{self.element}]"


def _value(x):
    x = np.asarray(x)
    return x.tolist() if x.ndim else x.item()


def _first_difference(a: np.ndarray, b: np.ndarray) -> int | None:
    """Index of the first differing row (bit-wise for floats), the shorter length if only lengths differ."""
    n = min(len(a), len(b))
    if n == 0:
        return None if len(a) == len(b) else 0
    av, bv = np.ascontiguousarray(a[:n]), np.ascontiguousarray(b[:n])
    if av.dtype != bv.dtype or av.shape[1:] != bv.shape[1:]:
        return 0
    if av.dtype.kind in "fc":
        av, bv = av.view(np.uint8).reshape(n, -1), bv.view(np.uint8).reshape(n, -1)
    diff = av != bv
    if diff.ndim > 1:
        diff = diff.reshape(n, -1).any(axis=1)
    hits = np.flatnonzero(diff)
    if hits.size:
        return int(hits[0])
    return None if len(a) == len(b) else n


def _check(step, field, a, b, what, iteration=None, index_map=None, array=None, rows=None) -> Divergence | None:
    i = _first_difference(a, b)
    if i is None:
        return None
    va = _value(a[i]) if i < len(a) else "<missing>"
    vb = _value(b[i]) if i < len(b) else "<missing>"
    index = int(index_map[i]) if index_map is not None and i < len(index_map) else i
    if rows is None:
        element = i
    elif i < len(rows):
        element = int(rows[i])
    else:  # only the lengths differ: the first missing row follows the last compared one
        element = int(rows[-1]) + 1 if len(rows) else None
    return Divergence(step, field, index, iteration, va, vb, what, array, element)


def compare_traces(a: Trace, b: Trace) -> Divergence | None:
    """None when the traces record the same run, bit for bit; else the first divergence."""
    for key in ("config", "primitives"):
        if a.meta[key] != b.meta[key]:
            return Divergence("input", key, None, None, a.meta[key], b.meta[key], array=f"meta/{key}")
    A, B = a.arrays, b.arrays
    n = a.primitives
    for name in ("frame/exponent", "morton/frame_lo", "morton/frame_hi", "morton/frame_scale"):
        if (d := _check(STEP_OF[name], name, A[name], B[name], "axis", array=name)):
            return d
    if (d := _check("morton_codes", "code", A["morton/codes"], B["morton/codes"], "primitive", array="morton/codes")):
        return d
    if (d := _check("sort", "order", A["sort/order"], B["sort/order"], "position", array="sort/order")):
        return d
    leaves = slice(n - 1, 2 * n - 1)
    leaf_rows = np.arange(n - 1, 2 * n - 1)
    for name in ("lo", "hi"):
        if (d := _check("sort", f"leaf {name}", A[f"nodes/{name}"][leaves], B[f"nodes/{name}"][leaves], "position",
                        array=f"nodes/{name}", rows=leaf_rows)):
            return d
    offsets, offsets_b = A["iterations/offsets"], B["iterations/offsets"]
    for k in range(min(a.iterations, b.iterations)):
        # Where iteration k starts and how many clusters it holds live in the offsets; runs that
        # agree on every earlier iteration agree on the start, so a difference there is the cause.
        if offsets[k] != offsets_b[k]:
            return Divergence("compaction", "start", None, k, int(offsets[k]), int(offsets_b[k]), "entry",
                              "iterations/offsets", k)
        ia, ib = a.iteration(k), b.iteration(k)
        count = min(len(ia["clusters"]), len(ib["clusters"]))
        rows = np.arange(int(offsets[k]), int(offsets[k]) + count)
        for f in ITERATION_FIELDS:
            # The cluster array iteration k starts from is what compaction k-1 (or the sort) left.
            step, at = (("sort", None) if k == 0 else ("compaction", k - 1)) if f == "clusters" else (STEP_OF_FIELD[f], k)
            if (d := _check(step, f, ia[f][:count], ib[f][:count], "cluster", at,
                            array=f"iterations/{f}", rows=rows)):
                return d
            if f == "new_node":
                slots = np.flatnonzero(ia[f] >= 0)
                ids = ia[f][slots]
                for name in ("left", "right", "lo", "hi"):
                    if (d := _check("mutual_merges", f"node {name}", A[f"nodes/{name}"][ids], B[f"nodes/{name}"][ids],
                                    "cluster", k, slots, array=f"nodes/{name}", rows=ids)):
                        return d
        if len(ia["clusters"]) != len(ib["clusters"]):
            return Divergence("compaction", "cluster count", None, k, len(ia["clusters"]), len(ib["clusters"]), "entry",
                              "iterations/offsets", k + 1)
    if a.iterations != b.iterations:
        return Divergence("compaction", "count", None, min(a.iterations, b.iterations), a.iterations, b.iterations,
                          array="iterations/offsets", element=min(a.iterations, b.iterations) + 1)
    ca, cb = a.collapse(), b.collapse()
    if (ca is None) != (cb is None):
        return Divergence("collapse", "present", None, None, ca is not None, cb is not None, array="collapse/state")
    if ca is not None:
        for f in COLLAPSE_FIELDS:
            if (d := _check("collapse", f, ca[f], cb[f], "node", array=f"collapse/{f}")):
                return d
    if (d := compare_bvh_arrays(a.bvh().arrays(), b.bvh().arrays(), prefix="bvh/")):
        return d
    return compare_all_arrays(A, B) or compare_meta(a.meta, b.meta)


def compare_bvh_arrays(a: dict, b: dict, prefix: str = "") -> Divergence | None:
    for name in a:
        if (d := _check("bvh", name, a[name], b[name], "prims entry" if name == "prims" else "node",
                        array=f"{prefix}{name}")):
            return d
    return None


def compare_all_arrays(A: dict[str, np.ndarray], B: dict[str, np.ndarray]) -> Divergence | None:
    """Every array, whole: presence, dtype, shape, then the first differing row."""
    for name in sorted(set(A) | set(B)):
        step = STEP_OF.get(name) or STEP_OF_GROUP.get(name.split("/", 1)[0], "arrays")
        if (name in A) != (name in B):
            if name in OPTIONAL_ARRAYS:
                continue
            return Divergence(step, f"{name} present", None, None, name in A, name in B, "array", name)
        a, b = A[name], B[name]
        if a.dtype != b.dtype or a.shape[1:] != b.shape[1:]:
            return Divergence(step, f"{name} layout", None, None, f"{a.dtype.str}{list(a.shape)}",
                              f"{b.dtype.str}{list(b.shape)}", "array", name)
        if (d := _check(step, name, _rows(a), _rows(b), "entry", array=name)):
            return d
    return None


def _rows(a: np.ndarray) -> np.ndarray:
    """The array as rows (a scalar is one row): the first difference names a row of the file."""
    if a.ndim == 0:
        return a.reshape(1)
    return a.reshape(a.shape[0], int(np.prod(a.shape[1:], dtype=np.int64)))


def compare_meta(a: dict, b: dict) -> Divergence | None:
    for key in sorted(set(a) | set(b)):
        if key in META_NOT_COMPARED:
            continue
        va, vb = a.get(key, "<missing>"), b.get(key, "<missing>")
        if va != vb:
            return Divergence("meta", key, None, None, va, vb, "entry", f"meta/{key}")
    return None
