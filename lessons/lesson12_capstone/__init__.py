"""Lesson 12 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "Capstone: the whole PLOC loop"
