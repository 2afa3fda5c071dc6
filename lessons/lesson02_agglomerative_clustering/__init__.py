"""Lesson 2 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "Agglomerative clustering and mutual pairs"
