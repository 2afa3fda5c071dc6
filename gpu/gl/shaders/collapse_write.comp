#version 430
// Step 5e, subtree collapsing, compaction: every kept node is written at its scanned index (its
// box, children by their new indices, or a leaf's primitive range), and every primitive goes to
// its final leaf's range at its left-to-right position within the leaf's subtree.
#include "common.glsl"
#include "collapse_node.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) readonly buffer NodeBoxes { float node_boxes[]; };
layout(std430, binding = 1) readonly buffer Children { int children[]; };
layout(std430, binding = 2) buffer Nodes { CollapseNode nodes[]; };
layout(std430, binding = 3) readonly buffer Scanned { uvec2 scanned[]; };  // (new index, first)
layout(std430, binding = 4) readonly buffer Order { int order[]; };
layout(std430, binding = 5) writeonly buffer OutBoxes { float out_boxes[]; };
layout(std430, binding = 6) writeonly buffer OutLinks { int out_links[]; };  // left, right, first, count
layout(std430, binding = 7) writeonly buffer OutPrims { int out_prims[]; };

uniform uint m;
uniform uint n;

void main() {
    uint v = gl_GlobalInvocationID.x;
    if (v >= m) return;
    CollapseNode node = nodes[v];
    if (node.state != STATE_INVALID) {
        uint u = scanned[v].x;
        nodes[v].new_id = int(u);
        for (uint a = 0u; a < 6u; a++) out_boxes[6u * u + a] = node_boxes[6u * v + a];
        bool leaf = node.state == STATE_LEAF;
        int l = children[2u * v], r = children[2u * v + 1u];
        out_links[4u * u] = leaf ? -1 : int(scanned[l].x);
        out_links[4u * u + 1u] = leaf ? -1 : int(scanned[r].x);
        out_links[4u * u + 2u] = leaf ? int(scanned[v].y) : -1;
        out_links[4u * u + 3u] = leaf ? int(node.primitives) : 0;
    }
    if (children[2u * v] < 0) {  // a primitive's leaf: place its primitive
        int holder = node.leaf_of;
        int place = int(scanned[holder].y) + node.start - nodes[holder].start;
        out_prims[place] = order[v - (n - 1u)];
    }
}
