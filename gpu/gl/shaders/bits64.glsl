// 64-bit unsigned integers as uvec2 (x: low word, y: high word): core GL 4.3 has no 64-bit
// integers, and Morton codes have up to 63 bits (cells of up to 63 bits with morton_axes =
// "nonflat" on a scene that spreads along one axis only). GLSL leaves shifts by >= 32
// undefined, so every shift below stays within 0 .. 31.

// floor(f) as an integer, for an integral float32 0 <= f < 2^64 (exact: it only moves bits).
uvec2 u64_from_float(float f) {
    uint bits = floatBitsToUint(f) & 0x7FFFFFFFu;  // -0.0 is 0
    int e = int(bits >> 23) - 127;
    if (e < 0) return uvec2(0u);
    uint m = (bits & 0x7FFFFFu) | 0x800000u;  // 24 significant bits
    if (e <= 23) return uvec2(m >> uint(23 - e), 0u);
    uint shift = uint(e - 23);                // 1 .. 40
    if (shift < 32u) return uvec2(m << shift, m >> (32u - shift));
    return uvec2(0u, m << (shift - 32u));
}

// 2^k - 1 for 0 <= k <= 63.
uvec2 u64_mask(uint k) {
    if (k < 32u) return uvec2((1u << k) - 1u, 0u);
    return uvec2(0xFFFFFFFFu, (1u << (k - 32u)) - 1u);
}

bool u64_less(uvec2 a, uvec2 b) { return a.y < b.y || (a.y == b.y && a.x < b.x); }

uint u64_bit(uvec2 v, uint b) { return b < 32u ? (v.x >> b) & 1u : (v.y >> (b - 32u)) & 1u; }

void u64_set_bit(inout uvec2 v, uint b, uint bit) {
    if (b < 32u) v.x |= bit << b;
    else v.y |= bit << (b - 32u);
}
