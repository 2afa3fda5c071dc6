#version 430
// Step 1a, boxes and centroids: the largest coordinate magnitude of the scene, from which
// geometry.frame_exponent derives E (the normalised frame scales by 2^-E, see geometry.py).
// For non-negative floats the bit patterns order as the values, so a uint max of |x|'s bits is
// the float max; the workgroup reduces in shared memory, then one atomicMax per workgroup
// (max is commutative, so the result does not depend on the order).
#include "common.glsl"
layout(local_size_x = WG) in;
#define BOUNDS 1u
#define BOUNDS_MIN 0u
#include "block_bounds.glsl"

layout(std430, binding = 0) readonly buffer Boxes { uint box_bits[]; };  // (N, 2, 3) float32
layout(std430, binding = 1) buffer State { uint state[]; };

uniform uint n_values;  // 6 N

void main() {
    uint t = gl_LocalInvocationID.x;
    uint m = 0u;
    for (uint i = gl_GlobalInvocationID.x; i < n_values; i += gl_NumWorkGroups.x * WG) {
        uint magnitude = box_bits[i] & 0x7FFFFFFFu;
        m = magnitude > m ? magnitude : m;
    }
    uint largest[1] = uint[1](m);
    block_bounds(largest);
    if (t == 0u) atomicMax(state[S_ABS_BITS], largest[0]);
}
