"""Lesson 10 (its page lesson.md, its code code.py)."""

TITLE = "From Walter et al. to H-PLOC: a short history"
