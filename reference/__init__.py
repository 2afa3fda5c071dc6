"""PLOC Lab's reference: the executable specification of PLOC and the data model every execution uses.

    from reference import build, Config, load_scene
    result = build(load_scene("builtin:city"), Config(radius=14, leaves="adaptive"), impl="vectorized")
    result.bvh.digest(), result.sah_cost(), result.iterations
"""

__version__ = "0.1.0"

from .bvh import Bvh, sah_cost  # noqa: E402
from .build import BuildResult, build, primitive_boxes  # noqa: E402
from .config import Config  # noqa: E402
from .errors import ConfigError, PlocError, SceneError, TraceError  # noqa: E402
from .trace import Trace  # noqa: E402
from .validate import validate  # noqa: E402


def load_scene(spec):
    """Load `builtin:NAME[:k=v,...]` or a mesh / .npy file as a validated Scene."""
    from .scenes import load_scene as _load

    return _load(spec)


__all__ = ["Bvh", "BuildResult", "Config", "ConfigError", "PlocError", "SceneError", "Trace", "TraceError",
           "build", "load_scene", "primitive_boxes", "sah_cost", "validate", "__version__"]
