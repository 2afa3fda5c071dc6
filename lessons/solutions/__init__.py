"""Worked solutions of the exercises (loaded by path by the checker and the tests)."""
