"""Lesson 1 (its page lesson.md, its code code.py)."""

TITLE = "BVHs and the SAH cost"
