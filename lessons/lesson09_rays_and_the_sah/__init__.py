"""Lesson 9 (its page lesson.md, its code code.py)."""

TITLE = "Tracing rays: the SAH predicts what rays pay"
