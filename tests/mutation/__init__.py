"""Planted bugs: the suite's independent checks must kill each one (docs/how-we-know.md)."""
