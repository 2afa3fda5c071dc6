"""Oracles written from the paper and the design, independent of the code they judge.

Nothing here imports the specification's formulas (geometry, morton, collapse, the builds): each
oracle states its rule itself, so a bug in the shared code cannot hide in the oracle too. The
trace is read through ploc.reference.spec.trace, whose format is the contract being judged.
"""
