#version 430
// The pass mutual_merges+compaction, steps 4b and 4c fused (sequential.mutual_merges and
// sequential.compaction; CUDA's mutual_merge_and_compaction), scan level 3 of
// mutual_merges.comp and mutual_merges_scan.comp: each workgroup scans its flags again and adds
// its scanned block offset. A merging slot i creates node next_free + rank with
// children (cluster i, cluster nn(i)) and the union boxes (input coordinates for the tree, the
// normalised frame for the next search); every kept slot moves its cluster, or the new node, to
// its scanned position in the next, shorter cluster array, so the order is preserved:
//
//   slot:      0   1   2   3   4        nn = 1 0 3 2 3      (0,1) and (2,3) are mutual pairs
//   merging:   1   0   1   0   0        ids  next_free-2, next_free-1
//   kept:      1   0   1   0   1        next array: [n01, n23, c4]
#include "common.glsl"
#include "cluster.glsl"
layout(local_size_x = WG) in;
#include "block_scan.glsl"

layout(std430, binding = 0) buffer State { uint state[]; };
layout(std430, binding = 1) readonly buffer ClustersIn { Cluster clusters[]; };
layout(std430, binding = 2) readonly buffer Nearest { int nn[]; };
layout(std430, binding = 3) writeonly buffer ClustersOut { Cluster clusters_out[]; };
layout(std430, binding = 4) readonly buffer BlockSums { uvec2 block_sums[]; };
layout(std430, binding = 5) buffer NodeBoxes { float node_boxes[]; };
layout(std430, binding = 6) writeonly buffer Children { int children[]; };
#ifdef RECORD
layout(std430, binding = 7) writeonly buffer Record { int record[]; };  // new_node, next_position
#endif

uniform uint parity;
#include "mutual_merges.glsl"

vec3 node_lo(int v) { return vec3(node_boxes[6 * v], node_boxes[6 * v + 1], node_boxes[6 * v + 2]); }
vec3 node_hi(int v) { return vec3(node_boxes[6 * v + 3], node_boxes[6 * v + 4], node_boxes[6 * v + 5]); }

void main() {
    int c = int(state[S_COUNT + parity]);
    int i = int(gl_GlobalInvocationID.x);
    uvec2 flags = merge_flags(i, c);
    uvec2 total;
    uvec2 rank = block_exclusive_scan(flags, total) + block_sums[gl_WorkGroupID.x];
    if (i >= c) return;
    Cluster cluster = clusters[i];
    int node = -1;
    if (flags.x != 0u) {
        Cluster other = clusters[nn[i]];
        node = int(state[S_NEXT_FREE + 1u - parity] + rank.x);
        int a = cluster.node, b = other.node;
        children[2 * node] = a;
        children[2 * node + 1] = b;
        vec3 lo = union_lo(node_lo(a), node_lo(b)), hi = union_hi(node_hi(a), node_hi(b));
        node_boxes[6 * node] = lo.x;
        node_boxes[6 * node + 1] = lo.y;
        node_boxes[6 * node + 2] = lo.z;
        node_boxes[6 * node + 3] = hi.x;
        node_boxes[6 * node + 4] = hi.y;
        node_boxes[6 * node + 5] = hi.z;
        cluster = make_cluster(union_lo(cluster_lo(cluster), cluster_lo(other)),
                               union_hi(cluster_hi(cluster), cluster_hi(other)), node);
    }
    if (flags.y != 0u) clusters_out[rank.y] = cluster;
#ifdef RECORD
    record[2 * i] = node;
    record[2 * i + 1] = flags.y != 0u ? int(rank.y) : -1;
#endif
}
