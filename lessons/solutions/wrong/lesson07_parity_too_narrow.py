"""Wrong on purpose (lesson 7): the robust rule's parity preference applied only at offset 1; at larger
offsets the lower slot wins, as in the paper rule."""


def tie_key(i: int, j: int, ties: str) -> tuple:
    if ties == "paper":
        return (j,)
    offset = abs(j - i)
    if offset == 1:
        prefers_ahead = i % 2 == 0
        return (offset, 0 if (j > i) == prefers_ahead else 1)
    return (offset, 0 if j < i else 1)
