"""Lesson 11 (its page lesson.md, its code code.py, its exercise exercise.comp and checks.py)."""

TITLE = "A compute shader: the nearest-neighbour search on the GPU"
