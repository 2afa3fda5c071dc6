"""Worked solution of lesson 7: the tie rules."""


def tie_key(i: int, j: int, ties: str) -> tuple:
    if ties == "paper":
        return (j,)  # the lowest slot wins
    # robust: the nearer offset first; at equal offsets, even i prefers i+1 and odd i prefers i-1,
    # so a run of equal clusters pairs up as (0, 1), (2, 3), ... all in one iteration.
    prefers_ahead = i % 2 == 0
    on_preferred_side = (j > i) == prefers_ahead
    return (abs(j - i), 0 if on_preferred_side else 1)
