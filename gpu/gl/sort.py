"""Step 3, sort: a stable LSD radix sort of (Morton code, primitive index) in 8-bit digits.

The keys start in primitive order and every pass is stable, so sorting by the code alone gives
the reference's order by (code, index). Core GL 4.3 has no 64-bit integers: a 63-bit code is two
uint32 words, sorted low word first, then high word (8 passes; 30-bit codes need the low word's
4). Each pass is a digit histogram per tile of 1024 keys (radix_histogram), an exclusive scan of
the histograms laid out digit-major (scan.py) and a stable scatter (radix_scatter).
"""

from __future__ import annotations

from ploc.gpu.gl.device import WG, Device, groups
from ploc.gpu.gl.scan import Scan

ITEMS = 4          # keys per invocation, as in radix_histogram.comp and radix_scatter.comp
TILE = WG * ITEMS  # keys per workgroup
DIGITS = 256


def radix_sort(device: Device, scan: Scan, keys_lo, keys_hi, values, n: int, morton_bits: int):
    """Sort (keys_hi, keys_lo, values) by key; returns the buffers holding the sorted arrays."""
    d = device
    tiles = groups(n, TILE)
    high = morton_bits > 32
    spare = [d.buffer("sort keys lo", 4 * n), d.buffer("sort keys hi", 4 * n if high else 4),
             d.buffer("sort values", 4 * n)]
    hist = d.buffer("sort histograms", 8 * DIGITS * tiles)
    offsets = d.buffer("sort offsets", 8 * DIGITS * tiles)
    histogram = d.kernel("radix_histogram.comp")
    scatter = d.kernel("radix_scatter.comp", **({"HIGH_WORDS": 1} if high else {}))
    current = [keys_lo, keys_hi, values]
    passes = [(0, s) for s in (0, 8, 16, 24)] + ([(1, s) for s in (0, 8, 16, 24)] if high else [])
    for word, shift in passes:
        d.run(histogram, tiles, {0: current[word], 1: hist}, n=n, shift=shift, tiles=tiles)
        scan.exclusive(hist, offsets, DIGITS * tiles)
        d.run(scatter, tiles, {0: current[0], 1: current[1], 2: current[2], 3: spare[0], 4: spare[1],
                               5: spare[2], 6: offsets}, n=n, shift=shift, tiles=tiles, high_word=word)
        current, spare = spare, current
    return current
