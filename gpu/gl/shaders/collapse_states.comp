#version 430
// Step 5c, subtree collapsing, top-down (batches in reverse creation order, the root's last):
// the children of an interior node become leaves if collapsible, else interior nodes; below a
// leaf every node is invalid. Each node also learns the first position of its primitives in
// left-to-right order (left child: the parent's; right child: after the left subtree's) and the
// final leaf that holds it.
#include "common.glsl"
#include "collapse_node.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 1) readonly buffer Children { int children[]; };
layout(std430, binding = 2) buffer Nodes { CollapseNode nodes[]; };
layout(std430, binding = 3) readonly buffer BatchRange { uint batch_range[]; };

uniform uint batch;

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= batch_range[2u * batch + 1u]) return;
    int v = int(batch_range[2u * batch] + t);
    int l = children[2 * v], r = children[2 * v + 1];
    uint state = nodes[v].state;
    int leaf_of = nodes[v].leaf_of, start = nodes[v].start;
    for (int k = 0; k < 2; k++) {
        int child = k == 0 ? l : r;
        uint child_state = state != STATE_INTERIOR ? STATE_INVALID
                         : nodes[child].collapsible != 0u ? STATE_LEAF : STATE_INTERIOR;
        nodes[child].state = child_state;
        nodes[child].leaf_of = child_state == STATE_LEAF ? child : leaf_of;
    }
    nodes[l].start = start;
    nodes[r].start = start + int(nodes[l].primitives);
}
