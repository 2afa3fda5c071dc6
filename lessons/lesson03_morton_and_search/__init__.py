"""Lesson 3 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "Morton codes and the windowed nearest-neighbour search"
