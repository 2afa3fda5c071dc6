#version 430
// Step 2, Morton codes (morton.code, sequential.morton_codes): each centroid axis of the code
// is quantised inside the centroid bounds, q = min(floor((c - c_min) * scale), 2^k - 1),
// and the cells of the code's m axes are interleaved first axis first (code bit m*b + (m-1-j) =
// bit b of the j-th axis; with the three axes: bit 3b+2 of x, 3b+1 of y, 3b of z).
//   Config.morton_axes = "nonflat": flat axes are left out, m < 3, and k = bits / m.
//   Config.morton_extended (Vinkler et al. 2017): k = (bits - S) / 3 and the box size's cell
//   (S bits) is inserted, one bit after every 6 spatial bits from the top (insert_size_bits).
// The scales 2^k / extent are the one division of PLOC; GLSL's division is not correctly
// rounded, so the host computes them with numpy float32 (morton.frame_for, which also chooses
// the layout: the axes, k and the size bits) and passes their bits. Codes and cells are
// carried as uvec2 (bits64.glsl): core GL 4.3 has no 64-bit integers.
#include "common.glsl"
#include "bits64.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) readonly buffer Centroids { float centroids[]; };
layout(std430, binding = 1) writeonly buffer KeysLo { uint keys_lo[]; };
layout(std430, binding = 2) writeonly buffer KeysHi { uint keys_hi[]; };
layout(std430, binding = 3) writeonly buffer Values { uint values[]; };
layout(std430, binding = 4) readonly buffer FrameBoxes { float frame_boxes[]; };

uniform uint n;
uniform uint axis_count;      // m: 3, or fewer with morton_axes = "nonflat"
uniform uvec3 axes;           // the code's axes, first axis first
uniform uint cell_bits;       // k
uniform uvec3 frame_lo_bits;  // c_min per axis, float bits
uniform uvec3 scale_bits;     // 2^k / extent per axis (0 for a flat axis), float bits
uniform uint size_bits;       // S of extended codes, 0 for plain codes
uniform uint size_scale_bits; // 2^S / size of the scene box, float bits
uniform uint low_bits;        // extended codes: spatial bits below the first size bit

// Extended codes: where spatial code bit p goes once the size bits are inserted.
uint extended_position(uint p) {
    if (size_bits == 0u || p < low_bits) return p;
    uint q = p - low_bits;
    return low_bits + 7u * (q / 6u) + 1u + q % 6u;
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= n) return;
    uvec2 code = uvec2(0u);
    uvec2 top = u64_mask(cell_bits);
    for (uint j = 0u; j < axis_count; j++) {
        uint a = axes[j];
        precise float cell = floor((centroids[3u * i + a] - uintBitsToFloat(frame_lo_bits[a]))
                                   * uintBitsToFloat(scale_bits[a]));
        uvec2 q = u64_from_float(cell);
        if (u64_less(top, q)) q = top;  // clamped on integers: 2^k - 1 may not be a float32
        for (uint b = 0u; b < cell_bits; b++)
            u64_set_bit(code, extended_position(axis_count * b + (axis_count - 1u - j)), u64_bit(q, b));
    }
    if (size_bits != 0u) {
        precise float dx = frame_boxes[6u * i + 3u] - frame_boxes[6u * i];
        precise float dy = frame_boxes[6u * i + 4u] - frame_boxes[6u * i + 1u];
        precise float dz = frame_boxes[6u * i + 5u] - frame_boxes[6u * i + 2u];
        precise float size = (dx + dy) + dz;  // morton.box_size
        precise float cell = floor((size - 0.0) * uintBitsToFloat(size_scale_bits));
        float limit = float((1u << size_bits) - 1u);
        uint s = uint(cell < limit ? cell : limit);
        for (uint g = 0u; g < size_bits; g++) u64_set_bit(code, low_bits + 7u * g, (s >> g) & 1u);
    }
    keys_lo[i] = code.x;
    keys_hi[i] = code.y;
    values[i] = i;
}
