"""Worked solution of lesson 6: the packed 64-bit key."""

import numpy as np


def pack_key(distance, tie_code: int) -> int:
    # A non-negative float32's bit pattern, read as an unsigned integer, orders like the float
    # itself (the exponent sits above the mantissa). So the distance's 32 bits go high, the tie
    # code low, and one unsigned comparison compares (distance, tie code).
    bits = int(np.float32(distance).view(np.uint32))
    return (bits << 32) | tie_code
