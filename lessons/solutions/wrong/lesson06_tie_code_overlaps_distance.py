"""Wrong on purpose (lesson 6): the distance shifted by 31 bits, so the tie code's top bit overlaps the
distance's lowest bit (only tie codes of 2^31 and more show it)."""

import numpy as np


def pack_key(distance, tie_code: int) -> int:
    return (int(np.float32(distance).view(np.uint32)) << 31) | tie_code
