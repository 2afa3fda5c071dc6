"""The stress suite under pytest (docs/robustness.md): ploc/reference/tools/stress/ holds the cases, the hostile files and
the runner; these tests run them over every registered PLOC execution, fuzz the loaders for a
bounded time, and check determinism and a million-triangle build."""
