"""Wrong on purpose (lesson 7): even i prefers i-1 and odd i prefers i+1."""


def tie_key(i: int, j: int, ties: str) -> tuple:
    if ties == "paper":
        return (j,)
    return (abs(j - i), 0 if (j > i) == (i % 2 == 1) else 1)
