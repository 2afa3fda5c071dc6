"""Exercise of lesson 6: the packed 64-bit key of the GPU nearest-neighbour search.

On the GPU, the threads that evaluate cluster i's candidates report them with one atomicMin on a
64-bit unsigned integer. Write `pack_key(distance, tie_code)` so that comparing two keys as
unsigned integers gives exactly the order of (distance, tie_code):

    pack_key(d1, t1) < pack_key(d2, t2)   exactly when   (d1, t1) < (d2, t2)

    distance   a numpy float32, never negative, possibly +inf, never NaN
    tie_code   an integer in [0, 2^32): the tie rule as a number, smaller wins

Return a Python int in [0, 2^64). Hint: numpy's `.view(np.uint32)` shows a float32's bits.

    cp lessons/lesson06_gpu_versions/exercise.py my_key.py
    ploc lesson check 6 my_key.py
"""

import numpy as np  # noqa: F401 (for you to use)


def pack_key(distance, tie_code: int) -> int:
    raise NotImplementedError("return one unsigned 64-bit integer ordering like (distance, tie_code)")
