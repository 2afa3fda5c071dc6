"""The schemas, each declared once; `make schemas` (reference/tools/schemas) writes every copy
another language needs from them, and tests/test_schemas.py fails when a committed copy differs.

    config.py    the build parameters: fields, kinds, defaults, ranges, spellings, help, messages
    trace.py     the trace's arrays: name, dtype, shape in N / M / K / S / B, step, presence
    gl_state.py  the GL execution's state buffer: the words that stay on the GPU between passes

They import nothing but the vocabulary (steps.py), so any layer may read them.
"""
