#version 430
// Step 5a, subtree collapsing: every node's surface area in the normalised frame
// (geometry.to_frame of the node box, then geometry.surface_area); a primitive's leaf is always
// collapsible with cost (c_I · SA) · 1. The root starts the top-down pass: interior, or the only
// leaf when N = 1.
#include "common.glsl"
#include "collapse_node.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) readonly buffer NodeBoxes { float node_boxes[]; };
layout(std430, binding = 1) readonly buffer Children { int children[]; };
layout(std430, binding = 2) writeonly buffer Nodes { CollapseNode nodes[]; };

uniform uint m;
uniform uint scale_bits;  // s = 2^-E
uniform float c_i;  // Config.c_i as float32 (uniforms.py)

void main() {
    uint v = gl_GlobalInvocationID.x;
    if (v >= m) return;
    float s = uintBitsToFloat(scale_bits);
    precise vec3 lo = vec3(node_boxes[6u * v], node_boxes[6u * v + 1u], node_boxes[6u * v + 2u]) * s;
    precise vec3 hi = vec3(node_boxes[6u * v + 3u], node_boxes[6u * v + 4u], node_boxes[6u * v + 5u]) * s;
    CollapseNode node;
    node.area = surface_area(lo, hi);
    bool primitive = children[2u * v] < 0;
    precise float cost_leaf = (c_i * node.area) * 1.0;
    node.primitives = primitive ? 1u : 0u;
    node.cost_leaf = primitive ? cost_leaf : 0.0;
    node.cost_interior = uintBitsToFloat(0x7F800000u);
    node.cost = node.cost_leaf;
    node.collapsible = 1u;
    node.state = v == 0u ? (m == 1u ? STATE_LEAF : STATE_INTERIOR) : STATE_INVALID;
    node.start = 0;
    node.leaf_of = v == 0u && m == 1u ? 0 : -1;
    node.new_id = -1;
    nodes[v] = node;
}
