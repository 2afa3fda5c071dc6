#version 430
// Step 1b, boxes and centroids: each box in the normalised frame (one multiplication by the
// power of two s = 2^-E, geometry.to_frame), its centroid lo*0.5 + hi*0.5 (geometry.centroid),
// the centroid bounds that the Morton quantisation needs and the scene box that extended codes
// need (atomicMin/Max on order-preserving bits, so the result is independent of the order in
// which workgroups finish).
#include "common.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) readonly buffer Boxes { float boxes[]; };        // (N, 2, 3)
layout(std430, binding = 1) buffer State { uint state[]; };
layout(std430, binding = 2) writeonly buffer FrameBoxes { float frame_boxes[]; };  // (N, 2, 3)
layout(std430, binding = 3) writeonly buffer Centroids { float centroids[]; };     // (N, 3)

uniform uint n;
#define BOUNDS 12u     // minima: centroid x, y, z, box lo x, y, z; maxima: centroid, box hi
#define BOUNDS_MIN 6u
#include "block_bounds.glsl"

// geometry.frame_exponent from the bits of max |x|: frexp's exponent, clamped to +-126.
int frame_exponent(uint bits) {
    if (bits == 0u) return 0;
    int biased = int(bits >> 23);
    int e = biased == 0 ? -126 : biased - 126;  // subnormal maxima clamp to -126 like normal ones
    return clamp(e, -126, 126);
}

void main() {
    uint t = gl_LocalInvocationID.x;
    uint i = gl_GlobalInvocationID.x;
    int e = frame_exponent(state[S_ABS_BITS]);
    float s = uintBitsToFloat(uint(127 - e) << 23);  // 2^-E, a normal float32
    uint bounds[12] = uint[12](0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFFFu,
                               0u, 0u, 0u, 0u, 0u, 0u);
    if (i < n) {
        precise vec3 lo = vec3(boxes[6u * i], boxes[6u * i + 1u], boxes[6u * i + 2u]) * s;
        precise vec3 hi = vec3(boxes[6u * i + 3u], boxes[6u * i + 4u], boxes[6u * i + 5u]) * s;
        precise vec3 c = lo * 0.5 + hi * 0.5;
        for (uint a = 0u; a < 3u; a++) {
            frame_boxes[6u * i + a] = lo[a];
            frame_boxes[6u * i + 3u + a] = hi[a];
            centroids[3u * i + a] = c[a];
            bounds[a] = ordered_bits(c[a]);
            bounds[6u + a] = bounds[a];
            bounds[3u + a] = ordered_bits(lo[a]);
            bounds[9u + a] = ordered_bits(hi[a]);
        }
    }
    block_bounds(bounds);
    if (t == 0u) {
        for (uint a = 0u; a < 3u; a++) {
            atomicMin(state[S_CENTROID_LO + a], bounds[a]);
            atomicMin(state[S_BOX_LO + a], bounds[3u + a]);
            atomicMax(state[S_CENTROID_HI + a], bounds[6u + a]);
            atomicMax(state[S_BOX_HI + a], bounds[9u + a]);
        }
        if (gl_WorkGroupID.x == 0u) state[S_EXPONENT] = uint(e);
    }
}
