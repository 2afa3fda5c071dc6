"""The error types every part of PLOC Lab raises.

Each error is raised once, at the boundary where bad data enters (a scene file, a trace file, a
command-line option), with a message that names what is wrong and where: the file, the line or
the primitive index. The CLI maps them to exit code 2.
"""


class PlocError(Exception):
    """Base class: a problem with the user's input, reported without a traceback."""


class SceneError(PlocError, ValueError):
    """A scene could not be loaded or failed validation (names the file and line or primitive)."""


class TraceError(PlocError, ValueError):
    """A trace or BVH file is missing, truncated, corrupt or of a newer format version."""


class ConfigError(PlocError, ValueError):
    """A build parameter is out of range (radius, tie rule, leaf policy, Morton bits)."""
