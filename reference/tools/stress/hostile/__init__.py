"""Hostile scene files: every way a file can lie, and the mutations the loader fuzzers apply.

    encoders.py  valid seed files in every format, written byte by byte, and the encoders the cases use
    table.py     the hostile files (`HostileFile`: a name, its bytes, the words its error must hold)
    harness.py   checking one: the loader under a time budget, then `ploc build` (exit 2, nothing left)
    fuzzer.py    byte-level mutations of the seeds (hypothesis in the tests, seeded in `ploc stress --fuzz`)
"""

from ploc.reference.tools.stress.hostile.encoders import SEEDS, TRIANGLES
from ploc.reference.tools.stress.hostile.fuzzer import EDIT_OPERATIONS, apply_edits, fuzz, fuzz_outcome
from ploc.reference.tools.stress.hostile.harness import LOAD_BUDGET_SECONDS, FileOutcome, check_file, write_case
from ploc.reference.tools.stress.hostile.table import FILES, HostileFile

__all__ = ["EDIT_OPERATIONS", "FILES", "FileOutcome", "HostileFile", "LOAD_BUDGET_SECONDS", "SEEDS", "TRIANGLES",
           "apply_edits", "check_file", "fuzz", "fuzz_outcome", "write_case"]
