"""Lesson 4 (its page lesson.md, its code code.py, its exercise exercise.py and checks.py)."""

TITLE = "The PLOC loop: search, merge, compaction"
