"""Deliberately wrong solutions: the tests check that the checker catches each."""
