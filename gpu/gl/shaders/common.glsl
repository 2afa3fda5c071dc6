// Shared by every PLOC shader: the workgroup size, the layout of the state buffer, and the
// float32 formulas of reference/spec/geometry.py, mirrored operation for operation.
//
// Bit exactness: every arithmetic result that feeds a decision or an output is `precise`, so the
// compiler may not contract a*b + c into an FMA or reorder it. Unions use explicit selects,
// `a < b ? a : b`, exactly as reference/spec/sequential.py's union (GLSL's min() returns its first
// argument on ties, which differs for -0.0 and +0.0).

#define WG 256u                 // invocations per workgroup, for every shader

// The state buffer: counters that stay on the GPU between dispatches (uint words).
#define S_ABS_BITS      0       // max |coordinate| as float bits (atomicMax)
#define S_EXPONENT      1       // E of the normalised frame, written by boxes_centroids.comp
#define S_CENTROID_LO   2       // 3 words: ordered bits of the smallest centroid per axis
#define S_CENTROID_HI   5       // 3 words: ordered bits of the largest centroid per axis
#define S_COUNT         8       // 2 words: cluster count, by iteration parity
#define S_NEXT_FREE     10      // 2 words: interior ids still unassigned are 0 .. next_free-1
#define S_ITERATIONS    12      // PLOC iterations run so far
#define S_TOTAL         13      // 2 words: the total of the last generic prefix scan
#define S_ARGS          16      // 2 x 3 words: indirect dispatch arguments, by parity
#define S_BOX_LO        24      // 3 words: ordered bits of the scene box (normalised frame), lo
#define S_BOX_HI        27      // 3 words: and hi
#define S_WORDS         32

// Float order as uint order (for atomicMin/atomicMax on floats): -0.0 sorts before +0.0.
uint ordered_bits(float f) {
    uint u = floatBitsToUint(f);
    return (u & 0x80000000u) != 0u ? ~u : (u | 0x80000000u);
}

// geometry.surface_area_xyz: SA = 2·((dx·dy + dy·dz) + dz·dx).
float surface_area(vec3 lo, vec3 hi) {
    precise float dx = hi.x - lo.x;
    precise float dy = hi.y - lo.y;
    precise float dz = hi.z - lo.z;
    precise float sa = 2.0 * ((dx * dy + dy * dz) + dz * dx);
    return sa;
}

// sequential.union: on equal coordinates the second box's value is kept.
vec3 union_lo(vec3 a, vec3 b) {
    return vec3(a.x < b.x ? a.x : b.x, a.y < b.y ? a.y : b.y, a.z < b.z ? a.z : b.z);
}
vec3 union_hi(vec3 a, vec3 b) {
    return vec3(a.x > b.x ? a.x : b.x, a.y > b.y ? a.y : b.y, a.z > b.z ? a.z : b.z);
}
