#version 430
// A deliberately wrong solution of lesson 11 (no tie rule: of equal distances the last one visited wins): the nearest-neighbour search of the GL build, as a GLSL compute shader.
// One invocation per cluster: cluster i looks at the clusters in slots i-r .. i+r (j != i, and
// inside 0 .. c-1) and writes the j with the smallest distance d(i, j) = surface area of the
// union of the two boxes, ties broken by the Config's tie rule (lesson 7). Everything outside
// `search` is given: the buffers, the uniforms, and the workgroup's window of boxes in shared
// memory (lesson 6). Check it with `ploc lesson check 11 THIS_FILE`: it runs the whole GL build
// with this shader in place of gpu/gl/shaders/nearest_neighbours.comp and compares the trace.
//
// Given, from common.glsl: surface_area(lo, hi), union_lo(a, b), union_hi(a, b) (the float32
// formulas of reference/spec/geometry.py, in their order), TIES_PAPER and TIES_ROBUST.
#include "common.glsl"
#include "cluster.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) buffer State { uint state[]; };
layout(std430, binding = 1) readonly buffer ClustersIn { Cluster clusters[]; };
layout(std430, binding = 2) writeonly buffer Nearest { int nn[]; };
layout(std430, binding = 3) writeonly buffer Distance { float dist[]; };

uniform uint parity;
uniform int radius;  // r of this iteration
uniform int ties;    // TIES_ROBUST or TIES_PAPER

#ifndef WINDOW_IN_BUFFER
shared float window[6][WINDOW_CAPACITY];  // the workgroup's boxes: lo x, y, z, hi x, y, z
#endif
int first_slot;  // the slot of window entry 0

// The box of the cluster in slot j (from shared memory, or the buffer for very wide windows).
vec3 box_lo(int j) {
#ifdef WINDOW_IN_BUFFER
    return cluster_lo(clusters[j]);
#else
    int w = j - first_slot;
    return vec3(window[0][w], window[1][w], window[2][w]);
#endif
}
vec3 box_hi(int j) {
#ifdef WINDOW_IN_BUFFER
    return cluster_hi(clusters[j]);
#else
    int w = j - first_slot;
    return vec3(window[3][w], window[4][w], window[5][w]);
#endif
}

// ---- your part ------------------------------------------------------------------------------
// The nearest neighbour of the cluster in slot i, among the c clusters of this iteration:
// best_j (the slot) and best_d (its distance). Every float result that decides something must be
// `precise` (no FMA contraction, no reordering), or the tree is not the reference's bit for bit.
void search(int i, int c, out int best_j, out float best_d) {
    best_j = -1;
    best_d = uintBitsToFloat(0x7F800000u);  // +inf: any finite distance beats it
    vec3 lo_i = box_lo(i), hi_i = box_hi(i);
    bool even = (i & 1) == 0;  // the robust rule: even slots prefer i + 1, odd ones i - 1
    int best_tie = 0x7FFFFFFF;
    int j_end = min(c - 1, i + radius);
    for (int j = max(0, i - radius); j <= j_end; j++) {
        if (j == i) continue;
        precise float d = surface_area(union_lo(lo_i, box_lo(j)), union_hi(hi_i, box_hi(j)));
        int tie = ties == TIES_PAPER ? j : 2 * abs(j - i) + ((j > i) == even ? 0 : 1);
        if (d <= best_d) {  // the last of equal distances
            best_d = d;
            best_tie = tie;
            best_j = j;
        }
    }
}
// ---- end of your part -----------------------------------------------------------------------

void main() {
    int c = int(state[S_COUNT + parity]);
    int t = int(gl_LocalInvocationID.x);
    first_slot = int(gl_WorkGroupID.x * WG) - radius;
#ifndef WINDOW_IN_BUFFER
    for (int s = t; s < int(WG) + 2 * radius; s += int(WG)) {
        int j = first_slot + s;
        if (j >= 0 && j < c) {
            for (int a = 0; a < 6; a++) window[a][s] = clusters[j].box[a];
        }
    }
    barrier();
#endif
    int i = first_slot + radius + t;
    if (i >= c) return;
    int j;
    float d;
    search(i, c, j, d);
    nn[i] = j;
    dist[i] = d;
}
