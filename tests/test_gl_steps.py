"""The GL building blocks on their own, against numpy: the radix sort and the prefix scan.

The equivalence tests see them only through whole builds; here their edge cases are direct:
sizes around the tile and block boundaries, all-equal keys (stability), 63-bit keys that differ
only in the high word, and a scan long enough for the multi-chunk block-sum pass.
"""

from __future__ import annotations

import numpy as np
import pytest

from ploc.gpu.gl.build import device_for
from ploc.gpu.gl.context import get_context
from ploc.gpu.gl.scan import Scan
from ploc.gpu.gl.sort import radix_sort


@pytest.fixture
def device():
    ctx = get_context()
    with ctx:
        d = device_for(ctx)
        yield d
        d.release()


def gpu_sort(device, codes: np.ndarray, morton_bits: int) -> np.ndarray:
    n = len(codes)
    state = device.buffer("state", 4 * 24)
    scan = Scan(device, max(256 * -(-n // 1024), 1), state)
    lo = device.buffer("lo", data=(codes & 0xFFFFFFFF).astype(np.uint32))
    hi = device.buffer("hi", data=(codes >> 32).astype(np.uint32))
    values = device.buffer("values", data=np.arange(n, dtype=np.uint32))
    out = radix_sort(device, scan, lo, hi, values, n, morton_bits)
    return device.read(out[2], np.int32, n)


@pytest.mark.parametrize("bits", [30, 63])
@pytest.mark.parametrize("n", [1, 255, 1024, 1025, 4097, 70_000])
def test_radix_sort_is_a_stable_sort_by_code(device, rng, n, bits):
    codes = rng.integers(0, 1 << bits, n, dtype=np.uint64)
    codes[rng.random(n) < 0.3] = codes[0]  # many duplicates: stability matters
    assert np.array_equal(gpu_sort(device, codes, bits), np.lexsort((np.arange(n), codes)))


def test_radix_sort_keeps_input_order_of_equal_keys(device):
    codes = np.full(3000, 12345, np.uint64)
    assert np.array_equal(gpu_sort(device, codes, 30), np.arange(3000))


def test_radix_sort_orders_by_the_high_word(device, rng):
    codes = (rng.integers(0, 1 << 31, 5000, dtype=np.uint64) << np.uint64(32)) | np.uint64(7)
    assert np.array_equal(gpu_sort(device, codes, 63), np.lexsort((np.arange(5000), codes)))


@pytest.mark.parametrize("n", [1, 1023, 1024, 1025, 300_000])
def test_exclusive_scan(device, rng, n):
    values = rng.integers(0, 5, (n, 2)).astype(np.uint32)
    state = device.buffer("state", 4 * 24)
    scan = Scan(device, n, state)
    src, dst = device.buffer("values", data=values), device.buffer("scanned", 8 * n)
    scan.exclusive(src, dst, n)
    expected = np.cumsum(values, axis=0, dtype=np.uint64) - values
    assert np.array_equal(device.read(dst, np.uint32, 2 * n).reshape(n, 2), expected.astype(np.uint32))
    assert device.read(state, np.uint32, 2, 4 * 13).tolist() == values.sum(axis=0).tolist()
