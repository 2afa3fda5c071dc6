"""The stress suite (docs/design.md §7, docs/robustness.md): scenes and files that real inputs contain and builders break on.

- cases.py: the geometric cases (float32 limits, degenerate geometry, sizes, radii) as
  deterministic generators, each with its configs and what it must prove;
- runner.py: builds each case with every registered PLOC execution and checks validity, the
  whole trace against the sequential specification, termination and the absence of crashes;
- hostile/: hostile scene files (truncated, garbage, huge header counts, non-UTF-8, NaN and
  infinity in text and binary formats) and the byte-level mutations the loader fuzzers apply
  (encoders, the table of files, the harness that checks one, the fuzzer: one module each);
- report.py: the cases x executions table (rich) and the JSON report of `ploc stress`;
- scale.py, plan_bench.py, refit_bench.py: the benchmarks (10M triangles and peak memory per
  triangle; the effect of each skip in the build plan; refitting an animation).
tests/stress/ runs the same cases under pytest; `ploc stress` runs them with a report.
"""
