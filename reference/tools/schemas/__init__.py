"""`make schemas`: the copies of the spec's schemas that other languages need, written from the
tables in reference/spec/schema/ and reference/io/limits.py (generate.py). The outputs are
committed; tests/test_schemas.py regenerates them and fails on any difference."""
