#version 430
// Step 5b, subtree collapsing, bottom-up: the nodes one PLOC iteration created (one batch, a
// contiguous id range) have their children in earlier batches or among the primitives' leaves,
// so the host dispatches the batches in creation order. collapse.collapse_decision, operation
// for operation:
//   cost_leaf = (c_I · SA) · n,  cost_interior = ((c_T · SA) + C(left)) + C(right)
//   collapsible = n <= k (fixed leaf size k) or cost_leaf < cost_interior (adaptive)
#include "common.glsl"
#include "collapse_node.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 1) readonly buffer Children { int children[]; };
layout(std430, binding = 2) buffer Nodes { CollapseNode nodes[]; };
layout(std430, binding = 3) readonly buffer BatchRange { uint batch_range[]; };

uniform uint batch;
uniform float c_t;   // Config.c_t, c_i as float32 (uniforms.py)
uniform float c_i;
uniform int leaves;  // Config.leaves: LEAVES_ADAPTIVE, or k >= 1 the maximum leaf size

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= batch_range[2u * batch + 1u]) return;
    int v = int(batch_range[2u * batch] + t);
    int l = children[2 * v], r = children[2 * v + 1];
    CollapseNode node = nodes[v];
    node.primitives = nodes[l].primitives + nodes[r].primitives;
    float area = node.area;
    precise float cost_leaf = (c_i * area) * float(node.primitives);
    precise float cost_interior = ((c_t * area) + nodes[l].cost) + nodes[r].cost;
    bool collapsible = leaves != LEAVES_ADAPTIVE ? node.primitives <= uint(leaves) : cost_leaf < cost_interior;
    node.cost_leaf = cost_leaf;
    node.cost_interior = cost_interior;
    node.collapsible = collapsible ? 1u : 0u;
    node.cost = collapsible ? cost_leaf : cost_interior;
    nodes[v] = node;
}
