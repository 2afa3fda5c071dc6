"""Built-in scenes, named `builtin:NAME[:key=value,...]`, e.g. `builtin:city:n=8,seed=3`.

Small procedural scenes for lessons, tests and benchmarks, plus three meshes bundled inside the
pyvista wheel (no download). The procedural ones are deterministic: numpy's default_rng with a
fixed default seed, float64 arithmetic, one final cast to float32, so the same spec gives the
same bytes on every machine. Each generator returns a raw array; the `Scene` constructor
validates it like any file. All parameters are integers with a documented range, so a typo or a
hostile value is an error, never a silent default or an out-of-memory crash.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ploc.reference.spec.errors import SceneError
from ploc.reference.spec.scene import box_triangles

PREFIX = "builtin:"
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Param:
    """An integer parameter of a built-in scene: its default and its inclusive range."""

    default: int
    low: int
    high: int


@dataclass(frozen=True)
class Builtin:
    make: Callable[..., np.ndarray]
    params: dict[str, Param] = field(default_factory=dict)

    @property
    def summary(self) -> str:
        """The generator's one-line docstring, with its parameters and defaults."""
        text = (self.make.__doc__ or "").strip().splitlines()[0].rstrip(".")
        if not self.params:
            return text
        defaults = ", ".join(f"{name}={p.default}" for name, p in self.params.items())
        return f"{text} ({defaults})"


# ---------------------------------------------------------------------------------------------
# Geometry helpers




def grid_triangles(origin, u, v, cells_u: int, cells_v: int) -> np.ndarray:
    """A parallelogram origin + s u + t v (s, t in [0, 1]) cut into cells, two triangles each."""
    origin, u, v = (np.asarray(a, dtype=np.float64) for a in (origin, u, v))
    s = np.arange(cells_u + 1) / cells_u
    t = np.arange(cells_v + 1) / cells_v
    points = origin + s[:, None, None] * u + t[None, :, None] * v  # (cells_u+1, cells_v+1, 3)
    a, b = points[:-1, :-1], points[1:, :-1]
    c, d = points[:-1, 1:], points[1:, 1:]
    return np.stack([np.stack([a, b, d], -2), np.stack([a, d, c], -2)], 2).reshape(-1, 3, 3)


def sphere_triangles(centre, radius: float, subdivisions: int) -> np.ndarray:
    """An icosphere (20 * 4**subdivisions triangles) from trimesh, moved and scaled."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return sphere.vertices[sphere.faces] + np.asarray(centre, dtype=np.float64)


# ---------------------------------------------------------------------------------------------
# Procedural scenes


def teaching(seed: int = 0) -> np.ndarray:
    """Forty flat boxes in five groups in the xy plane, for 2D lessons and plots."""
    rng = np.random.default_rng(seed)
    centres = np.array([[2.0, 2.0], [8.0, 2.5], [5.0, 5.5], [1.5, 8.0], [8.5, 8.5]])
    per_group = 8
    count = len(centres) * per_group
    middle = np.repeat(centres, per_group, axis=0) + rng.normal(0.0, 0.6, (count, 2))
    half = rng.uniform(0.15, 0.4, middle.shape)
    # A thin z extent keeps the boxes 3D (non-zero volume) while they read as 2D rectangles.
    lo = np.column_stack([middle - half, np.zeros(count)])
    hi = np.column_stack([middle + half, np.full(count, 0.1)])
    return np.stack([lo, hi], axis=1).astype(np.float32)


def city(n: int = 16, seed: int = 0) -> np.ndarray:
    """A grid city: a ground of 8 triangles and n x n box buildings of varied heights."""
    rng = np.random.default_rng(seed)
    # Each building stands on a unit lot; the gaps between footprints are the streets.
    lot = np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="ij"), -1).reshape(-1, 2)
    width = rng.uniform(0.5, 0.8, (n * n, 2))
    offset = rng.uniform(0.0, 1.0, (n * n, 2)) * (0.9 - width)
    # Cubing a uniform gives many low buildings and a few towers, like a real skyline.
    height = 0.3 + 6.0 * rng.uniform(0.0, 1.0, n * n) ** 3
    lo = np.column_stack([lot + 0.05 + offset, np.zeros(n * n)])
    hi = np.column_stack([lot + 0.05 + offset + width, height])
    ground = grid_triangles([-1.0, -1.0, 0.0], [n + 2.0, 0, 0], [0, n + 2.0, 0], 2, 2)
    return np.concatenate([ground, box_triangles(lo, hi)]).astype(np.float32)


def random(n: int = 1000, seed: int = 0) -> np.ndarray:
    """Random small triangles around random centres in the unit cube."""
    rng = np.random.default_rng(seed)
    # Triangle size shrinks with n so the overlap per point of space stays about constant.
    half = 0.5 / np.cbrt(n)
    centres = rng.uniform(half, 1.0 - half, (n, 1, 3))
    return (centres + rng.uniform(-half, half, (n, 3, 3))).astype(np.float32)


def room() -> np.ndarray:
    """A room (floor, walls, ceiling) with a table, four chairs and three spheres."""
    size_x, size_y, size_z = 8.0, 6.0, 3.0
    shell = [
        grid_triangles([0, 0, 0], [size_x, 0, 0], [0, size_y, 0], 8, 6),  # floor
        grid_triangles([0, 0, size_z], [0, size_y, 0], [size_x, 0, 0], 8, 6),  # ceiling
        grid_triangles([0, 0, 0], [0, 0, size_z], [size_x, 0, 0], 8, 3),  # wall y = 0
        grid_triangles([0, size_y, 0], [size_x, 0, 0], [0, 0, size_z], 8, 3),  # wall y = max
        grid_triangles([0, 0, 0], [0, size_y, 0], [0, 0, size_z], 6, 3),  # wall x = 0
        grid_triangles([size_x, 0, 0], [0, 0, size_z], [0, size_y, 0], 6, 3),  # wall x = max
    ]
    table = _table(centre=(4.0, 3.0), half=(1.0, 0.6), height=0.75)
    chairs = [_chair((4.0 + dx, 3.0 + dy), facing) for dx, dy, facing in
              [(-1.5, 0, "+x"), (1.5, 0, "-x"), (0, -1.1, "+y"), (0, 1.1, "-y")]]
    spheres = [
        sphere_triangles([3.6, 3.0, 0.95], 0.2, 3),  # on the table
        sphere_triangles([1.2, 1.0, 0.5], 0.5, 3),  # on the floor
        sphere_triangles([6.8, 5.0, 0.35], 0.35, 3),
    ]
    return np.concatenate([*shell, table, *chairs, *spheres]).astype(np.float32)


def _table(centre, half, height: float) -> np.ndarray:
    cx, cy = centre
    hx, hy = half
    top = box_triangles([cx - hx, cy - hy, height - 0.05], [cx + hx, cy + hy, height])
    legs = [box_triangles([x - 0.04, y - 0.04, 0.0], [x + 0.04, y + 0.04, height - 0.05])
            for x in (cx - hx + 0.1, cx + hx - 0.1) for y in (cy - hy + 0.1, cy + hy - 0.1)]
    return np.concatenate([top, *legs])


def _chair(centre, facing: str) -> np.ndarray:
    cx, cy = centre
    seat_z, half = 0.45, 0.22
    seat = box_triangles([cx - half, cy - half, seat_z - 0.04], [cx + half, cy + half, seat_z])
    legs = [box_triangles([x - 0.03, y - 0.03, 0.0], [x + 0.03, y + 0.03, seat_z - 0.04])
            for x in (cx - half + 0.04, cx + half - 0.04)
            for y in (cy - half + 0.04, cy + half - 0.04)]
    # The back stands on the side away from the table the chair faces.
    sign = -1.0 if facing[0] == "+" else 1.0
    if facing[1] == "x":
        x = cx + sign * (half - 0.02)
        back = box_triangles([x - 0.02, cy - half, seat_z], [x + 0.02, cy + half, 1.0])
    else:
        y = cy + sign * (half - 0.02)
        back = box_triangles([cx - half, y - 0.02, seat_z], [cx + half, y + 0.02, 1.0])
    return np.concatenate([seat, *legs, back])


def copies(n: int = 64) -> np.ndarray:
    """n identical copies of one triangle: the adversarial case for tie rules."""
    triangle = np.array([[0.1, 0.2, 0.3], [0.9, 0.25, 0.35], [0.4, 0.8, 0.6]])
    return np.repeat(triangle[None], n, axis=0).astype(np.float32)


# ---------------------------------------------------------------------------------------------
# Meshes bundled with pyvista


def _pyvista_mesh(loader: str) -> np.ndarray:
    from pyvista import examples  # imported here: pyvista is slow to import

    mesh = getattr(examples, loader)().triangulate()
    return np.asarray(mesh.points, dtype=np.float32)[mesh.regular_faces]


def airplane() -> np.ndarray:
    """pyvista's airplane mesh (2,452 triangles)."""
    return _pyvista_mesh("load_airplane")


def ant() -> np.ndarray:
    """pyvista's ant mesh (912 triangles)."""
    return _pyvista_mesh("load_ant")


def nut() -> np.ndarray:
    """pyvista's nut mesh (1,046 triangles)."""
    return _pyvista_mesh("load_nut")


# ---------------------------------------------------------------------------------------------
# Registry and spec parsing

SEED = Param(0, 0, MAX_SEED)
BUILTINS: dict[str, Builtin] = {
    "airplane": Builtin(airplane),
    "ant": Builtin(ant),
    # 1024 per side is 12.6 million triangles (450 MB), the most a lab machine should build.
    "city": Builtin(city, {"n": Param(16, 1, 1024), "seed": SEED}),
    "copies": Builtin(copies, {"n": Param(64, 1, 10_000_000)}),
    "nut": Builtin(nut),
    "random": Builtin(random, {"n": Param(1000, 1, 10_000_000), "seed": SEED}),
    "room": Builtin(room),
    "teaching": Builtin(teaching, {"seed": SEED}),
}


def builtin_names() -> list[str]:
    """The built-in scene names, sorted."""
    return sorted(BUILTINS)


def describe_builtins() -> list[tuple[str, str]]:
    """(name, one-line description with parameters) for each built-in scene, sorted by name."""
    return [(name, BUILTINS[name].summary) for name in builtin_names()]


def is_builtin_spec(spec: object) -> bool:
    return isinstance(spec, str) and spec.startswith(PREFIX)


def make_builtin(spec: str) -> np.ndarray:
    """Generate the raw primitive array of `builtin:NAME[:key=value,...]` (Scene validates it)."""
    name, _, param_text = spec[len(PREFIX):].partition(":")
    if name not in BUILTINS:
        raise SceneError(f"{spec}: unknown built-in scene {name!r}; "
                         f"valid: {', '.join(builtin_names())}")
    builtin = BUILTINS[name]
    params = _parse_params(spec, name, builtin.params, param_text)
    if name in PRIMITIVE_COUNTS:  # checked before generating: the parameters say how many there will be
        from ploc.reference.io.limits import MAX_PRIMITIVES
        full = {key: p.default for key, p in builtin.params.items()} | params
        MAX_PRIMITIVES.check(PRIMITIVE_COUNTS[name](**full), spec, "primitive count", SceneError)
    return builtin.make(**params)


def identical_primitives(spec: str) -> int | None:
    """How many identical primitives `builtin:copies:n=N` holds (None for other specs): the count
    `--ties paper` is limited by, known before the scene is generated."""
    if not is_builtin_spec(spec) or spec[len(PREFIX):].partition(":")[0] != "copies":
        return None
    params = _parse_params(spec, "copies", BUILTINS["copies"].params, spec[len(PREFIX):].partition(":")[2])
    return params.get("n", BUILTINS["copies"].params["n"].default)


# The primitive count of each scene whose size is a parameter (ground + 12 triangles per building).
PRIMITIVE_COUNTS = {"city": lambda n, seed: 8 + 12 * n * n, "random": lambda n, seed: n, "copies": lambda n: n}


def _parse_params(spec: str, name: str, params: dict[str, Param], text: str) -> dict[str, int]:
    valid = ", ".join(params) if params else "none"
    values: dict[str, int] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        key, equals, raw = (part.strip() for part in item.partition("="))
        if key not in params:
            raise SceneError(f"{spec}: unknown parameter {key!r} for builtin:{name}; "
                             f"valid: {valid}")
        if not equals:
            raise SceneError(f"{spec}: parameter {key!r} needs a value ({key}=VALUE)")
        if key in values:
            raise SceneError(f"{spec}: parameter {key!r} given twice")
        values[key] = _parse_int(spec, key, raw, params[key])
    return values


def _parse_int(spec: str, key: str, raw: str, param: Param) -> int:
    try:
        value = int(raw)
    except ValueError:
        raise SceneError(f"{spec}: parameter {key}={raw!r} is not an integer") from None
    if not param.low <= value <= param.high:
        raise SceneError(f"{spec}: parameter {key}={value} is out of range "
                         f"[{param.low}, {param.high}]")
    return value
