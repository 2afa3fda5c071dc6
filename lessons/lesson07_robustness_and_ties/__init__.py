"""Lesson 7 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "Numerical robustness and the tie rules"
