"""What `ploc bench` measures: one Method per row of its table.

- PLOC, the vectorized reference execution (the fastest PLOC execution every machine has), for
  each radius r and leaf mode; the option variants (radius_schedule="grow", morton_extended=True)
  at the same radii with adaptive leaves, so each is read against plain PLOC at the same r.
- Every other registered PLOC execution that is available here (native, GPU ...), at the
  paper's r = 14 (the native build, the fast one, at every radius); it must build the
  reference's tree, and the bench checks the digest.
  The sequential specification is pure Python: only on scenes up to SEQUENTIAL_LIMIT.
- The baselines: LBVH, full-sweep SAH and (up to EXACT_LIMIT primitives) exact clustering.
- The PLOC paper's other competitors and PLOC's successor, each at its paper's preset, with
  adaptive leaves as in the paper's comparison (PAPER_BASELINES): HLBVH, ATRBVH, AAC-fast,
  AAC-HQ, and H-PLOC (numpy) at r = 8 and at PLOC's r = 14.
- The C++ versions of LBVH, HLBVH and ATRBVH (not in quick runs), adaptive leaves.
- Embree at low, medium and high quality: its own build time (the scene commit), and for low and
  medium the SAH and ray cost of its binary tree from rtcBuildBVH (embree.py says why not high).
"""

from __future__ import annotations

from dataclasses import dataclass

from ploc.reference.tools import executions
from ploc.reference.spec.config import Config

RADII = (1, 2, 4, 8, 14, 25, 50, 100)
LEAVES = ("1", "adaptive")
EXACT_LIMIT = 7_000
SEQUENTIAL_LIMIT = 5_000
QUICK_RADII = (1, 14)
# (registry name, row label, radius or None): the paper's comparison beside PLOC (adaptive leaves).
NATIVE_BASELINES = ("lbvh-native", "hlbvh-native", "atrbvh-native")
PAPER_BASELINES = (("hlbvh", "HLBVH", None), ("atrbvh", "ATRBVH", None), ("aac-fast", "AAC-fast", None),
                   ("aac-hq", "AAC-HQ", None), ("hploc", "H-PLOC r=8", 8), ("hploc", "H-PLOC r=14", 14))


@dataclass(frozen=True)
class Method:
    name: str                 # the row label, e.g. "PLOC r=14", "PLOC grow r=14", "LBVH", "Embree medium"
    family: str               # ploc, ploc-grow, ploc-extended, execution, lbvh, sweep, exact, embree,
                              # hlbvh, atrbvh, aac-fast, aac-hq, hploc
    leaves: str | None        # the leaf policy (None: Embree's own, leaves <= 8 by its SAH)
    impl: str | None = None   # registry name (None for Embree)
    config: Config | None = None
    quality: str | None = None  # Embree's build quality
    limit: int | None = None  # largest scene (primitives) it runs on

    @property
    def key(self) -> str:
        return self.name if self.leaves is None else f"{self.name} [{self.leaves}]"

    @property
    def radius(self) -> int | None:
        return self.config.radius if self.config is not None and self.family.startswith("ploc") else None

    def skip_reason(self, scene) -> str | None:
        if self.limit is not None and len(scene) > self.limit:
            return f"{self.name} runs on scenes of at most {self.limit} primitives ({len(scene)} here)"
        if self.family == "embree" and scene.kind != "triangles":
            return "Embree builds triangles; this scene is boxes"
        return None


def method_list(quick: bool = False, radii=None, sah: tuple[float, float] = (3.0, 2.0)) -> list[Method]:
    radii = tuple(radii or (QUICK_RADII if quick else RADII))
    c_t, c_i = sah
    base = Config(c_t=c_t, c_i=c_i)
    methods = []
    for leaves in LEAVES:
        for r in radii:
            methods.append(Method(f"PLOC r={r}", "ploc", leaves, "vectorized", base.replace(radius=r, leaves=leaves)))
    for r in (radii if not quick else radii[-1:]):
        cfg = base.replace(radius=r, leaves="adaptive")
        methods.append(Method(f"PLOC grow r={r}", "ploc-grow", "adaptive", "vectorized",
                              cfg.replace(radius_schedule="grow")))
        methods.append(Method(f"PLOC extended r={r}", "ploc-extended", "adaptive", "vectorized",
                              cfg.replace(morton_extended=True)))
    for name in executions.names():
        if name == "vectorized" or executions.get(name).unavailable() is not None:
            continue
        limit = SEQUENTIAL_LIMIT if name == "sequential" else None
        # The native build is the fast PLOC: every radius, so its time/quality curve is measured too.
        for r in (radii if name == "native" else [14]):
            for leaves in LEAVES:
                methods.append(Method(f"PLOC r={r} ({name})", "execution", leaves, name,
                                      base.replace(radius=r, leaves=leaves), limit=limit))
    for impl, label, limit in (("lbvh", "LBVH", None), ("sweep", "Sweep SAH", None), ("exact", "Exact clustering", EXACT_LIMIT)):
        for leaves in LEAVES:
            methods.append(Method(label, impl, leaves, impl, base.replace(leaves=leaves), limit=limit))
    for impl, label, radius in PAPER_BASELINES:
        if quick and radius not in (None, 8):
            continue
        cfg = base.replace(leaves="adaptive", radius=radius or base.radius)
        methods.append(Method(label, impl, "adaptive", impl, cfg))
    # The C++ LBVH, HLBVH and ATRBVH (baselines/native/): their numpy twins' trees, timed as native code.
    for impl in NATIVE_BASELINES if not quick else ():
        if executions.get(impl).unavailable() is None:
            family = impl.removesuffix("-native")
            label = {"lbvh": "LBVH", "hlbvh": "HLBVH", "atrbvh": "ATRBVH"}[family]
            methods.append(Method(f"{label} (native)", family, "adaptive", impl, base.replace(leaves="adaptive")))
    from ploc.reference.tools.embree import unavailable

    if unavailable() is None:
        for quality in ("low", "medium", "high"):
            methods.append(Method(f"Embree {quality}", "embree", None, quality=quality))
    return methods


def unavailable_executions() -> dict[str, str]:
    """Registered PLOC executions the bench cannot run here, with the reason (for the report)."""
    out = {}
    for name in executions.names():
        reason = executions.get(name).unavailable()
        if reason:
            out[name] = reason
    from ploc.reference.tools.embree import unavailable

    if unavailable():
        out["embree"] = unavailable()
    return out
