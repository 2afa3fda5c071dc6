"""Wrong on purpose (lesson 6): the tie code in the high bits, so it outranks the distance."""

import numpy as np


def pack_key(distance, tie_code: int) -> int:
    return (tie_code << 32) | int(np.float32(distance).view(np.uint32))
