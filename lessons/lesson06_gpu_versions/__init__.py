"""Lesson 6 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "The GPU versions"
