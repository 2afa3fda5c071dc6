#version 430
// Step 4a, nearest-neighbour search: cluster i looks at clusters i-r .. i+r (j != i) and picks
// the j minimising (d(i, j), tie key), d = SA of the union box (sequential.nearest_neighbour).
// A workgroup of WG clusters first loads its window of WG + 2r boxes into shared memory
// (WINDOW_CAPACITY boxes of 24 bytes: at most 30 KB, under the 32 KB GL guarantees); radii too
// wide for that read the boxes from the buffer (WINDOW_IN_BUFFER). The minimum is taken over the
// full key, so the visiting order cannot change the result:
//   robust: key (d, 2|j-i| + 0 if j is on i's preferred side else 1); even i prefers i+1;
//   paper:  key (d, j): the lowest index wins.
#include "common.glsl"
#include "cluster.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) buffer State { uint state[]; };
layout(std430, binding = 1) readonly buffer ClustersIn { Cluster clusters[]; };
layout(std430, binding = 2) writeonly buffer Nearest { int nn[]; };
layout(std430, binding = 3) writeonly buffer Distance { float dist[]; };

uniform uint parity;
uniform int radius;  // Config.radius_at(k) (uniforms.py)
uniform int ties;    // Config.ties: TIES_ROBUST or TIES_PAPER (uniforms.py)

#ifndef WINDOW_IN_BUFFER
shared float window[6][WINDOW_CAPACITY];  // lo x, y, z, hi x, y, z (no vec3 padding)
#endif

void main() {
    int c = int(state[S_COUNT + parity]);
    int t = int(gl_LocalInvocationID.x);
    int first = int(gl_WorkGroupID.x * WG) - radius;  // slot of window entry 0
#ifndef WINDOW_IN_BUFFER
    for (int s = t; s < int(WG) + 2 * radius; s += int(WG)) {
        int j = first + s;
        if (j >= 0 && j < c) {
            for (int a = 0; a < 6; a++) window[a][s] = clusters[j].box[a];
        }
    }
    barrier();
#endif
    int i = first + radius + t;
    if (i >= c) return;
#ifdef WINDOW_IN_BUFFER
    vec3 lo_i = cluster_lo(clusters[i]), hi_i = cluster_hi(clusters[i]);
#else
    int w = i - first;
    vec3 lo_i = vec3(window[0][w], window[1][w], window[2][w]);
    vec3 hi_i = vec3(window[3][w], window[4][w], window[5][w]);
#endif
    bool even = (i & 1) == 0;
    float best_d = uintBitsToFloat(0x7F800000u);  // +inf: any finite distance beats it
    int best_tie = 0x7FFFFFFF, best_j = -1;
    int j_end = min(c - 1, i + radius);
    for (int j = max(0, i - radius); j <= j_end; j++) {
        if (j == i) continue;
#ifdef WINDOW_IN_BUFFER
        vec3 lo_j = cluster_lo(clusters[j]), hi_j = cluster_hi(clusters[j]);
#else
        int v = j - first;
        vec3 lo_j = vec3(window[0][v], window[1][v], window[2][v]);
        vec3 hi_j = vec3(window[3][v], window[4][v], window[5][v]);
#endif
        precise float d = surface_area(union_lo(lo_i, lo_j), union_hi(hi_i, hi_j));
        int tie = ties == TIES_PAPER ? j : 2 * abs(j - i) + ((j > i) == even ? 0 : 1);
        if (d < best_d || (d == best_d && tie < best_tie)) {
            best_d = d;
            best_tie = tie;
            best_j = j;
        }
    }
    nn[i] = best_j;
    dist[i] = best_d;
}
