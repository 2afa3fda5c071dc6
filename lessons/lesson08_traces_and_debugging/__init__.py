"""Lesson 8 (its page lesson.md, its code code.py)."""

TITLE = "Reading a trace and debugging a build"
