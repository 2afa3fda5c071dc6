"""Lesson 5 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "Subtree collapsing"
