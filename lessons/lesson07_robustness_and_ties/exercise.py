"""Exercise of lesson 7: the tie rules.

Write `tie_key(i, j, ties)`: what decides between candidates j of cluster i at equal distance;
the smaller key wins (compare tuples). Two rules:

    "paper"   the lowest slot index wins (the original code's rule)
    "robust"  the nearer offset |j - i| wins; at equal offsets (every offset: 1, 2, 3, ...) an even
              i prefers the candidate above it (j = i + 1, i + 2, ...) and an odd i the one below
              (j = i - 1, i - 2, ...)

Your key need not equal the reference's; it must rank the candidates the same way, and never
give two different candidates equal keys.

Copy this file, fill in the body, then check it inside the reference pipeline:

    cp lessons/lesson07_robustness_and_ties/exercise.py my_ties.py
    ploc lesson check 7 my_ties.py
"""


def tie_key(i: int, j: int, ties: str) -> tuple:
    raise NotImplementedError("return a tuple: smaller wins")
