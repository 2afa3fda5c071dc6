"""Buffers, dispatches and read backs on one GL context: the thin layer the PLOC steps use.

Every dispatch is followed by a memory barrier (shader storage writes become visible to the
next dispatch, and indirect arguments written by a shader to the next indirect dispatch). Buffer
sizes and workgroup counts are checked against the driver's limits (GL 4.3 guarantees only
16 MB per storage block and 65535 workgroups), so a scene too large for a driver gets an error
naming the buffer, instead of a silent wrong result.
"""

from __future__ import annotations

import numpy as np

from ploc.reference.spec.errors import ConfigError

from ploc.gpu.gl.programs import Programs

WG = 256  # invocations per workgroup, as common.glsl's WG


def groups(count: int, per_group: int = WG) -> int:
    return max(1, -(-count // per_group))


class Device:
    def __init__(self, ctx) -> None:
        self.ctx = ctx
        self.programs = Programs(ctx)
        self.max_block = int(ctx.info.get("GL_MAX_SHADER_STORAGE_BLOCK_SIZE") or 1 << 24)
        self.max_groups = int(ctx.info["GL_MAX_COMPUTE_WORK_GROUP_COUNT"][0])
        self._owned: list = []
        self._bound: dict[int, object] = {}     # storage binding -> buffer, within one build
        self._uniforms: dict[tuple, object] = {}  # (program, name) -> value last set

    # Buffers -------------------------------------------------------------------------------
    def buffer(self, what: str, nbytes: int = 0, data: np.ndarray | None = None):
        size = data.nbytes if data is not None else nbytes
        if size > self.max_block:
            raise ConfigError(f"GL buffer {what!r} needs {size} bytes, more than this driver's storage block limit "
                              f"(GL_MAX_SHADER_STORAGE_BLOCK_SIZE = {self.max_block}); use a smaller scene or "
                              f"another execution")
        size = max(size, 16)  # zero-sized buffers are not allowed
        if data is not None:
            raw = np.ascontiguousarray(data).tobytes()
            buf = self.ctx.buffer(raw + bytes(size - len(raw)))
        else:
            buf = self.ctx.buffer(reserve=size)
            buf.clear()
        self._owned.append(buf)
        return buf

    def read(self, buf, dtype, count: int, offset: int = 0) -> np.ndarray:
        dtype = np.dtype(dtype)
        if count == 0:
            return np.zeros(0, dtype)
        return np.frombuffer(buf.read(size=count * dtype.itemsize, offset=offset), dtype=dtype).copy()

    def release(self) -> None:
        for buf in self._owned:
            buf.release()
        self._owned.clear()
        self._bound.clear()

    # Dispatches ----------------------------------------------------------------------------
    def kernel(self, name: str, **defines):
        return self.programs.get(name, **defines)

    def _prepare(self, program, buffers: dict, uniforms: dict, config: dict | None = None) -> None:
        # Binds and uniform values persist in GL, so unchanged ones are not sent again: on a GPU
        # the host's calls per dispatch, not the dispatch itself, bound a small iteration.
        for binding, buf in buffers.items():
            if self._bound.get(binding) is not buf:
                buf.bind_to_storage_buffer(binding)
                self._bound[binding] = buf
        for name, value in uniforms.items():
            if not self._set(program, name, value) and f" {name};" not in program.ploc_source:
                raise KeyError(f"GL shader {program.ploc_name} has no uniform {name!r}")  # a typo
        for name, value in (config or {}).items():  # uniforms.config_uniforms: those the shader declares
            self._set(program, name, value)

    def _set(self, program, name: str, value) -> bool:
        """Set uniform `name` unless unchanged; False when the program has no such active uniform."""
        key = (id(program), name)
        if self._uniforms.get(key) == value:
            return True
        if name not in program:
            return False
        if isinstance(value, np.float32):
            program[name].write(value.tobytes())  # the float32's own bytes: no rounding on the way
        else:
            program[name] = value
        self._uniforms[key] = value
        return True

    def run(self, program, group_count: int, buffers: dict, config: dict | None = None, **uniforms) -> None:
        """Dispatch `program`; `uniforms` must be the shader's, `config` (uniforms.config_uniforms)
        sets those of the Config the shader declares."""
        if group_count > self.max_groups:
            raise ConfigError(f"GL shader {program.ploc_name} needs {group_count} workgroups, more than this "
                              f"driver's limit of {self.max_groups}; use a smaller scene or another execution")
        self._prepare(program, buffers, uniforms, config)
        program.run(group_count)
        self.ctx.memory_barrier()

    def run_indirect(self, program, args, offset: int, buffers: dict, config: dict | None = None,
                     **uniforms) -> None:
        self._prepare(program, buffers, uniforms, config)
        program.run_indirect(args, offset)
        self.ctx.memory_barrier()
