#version 430
// Step 5b, subtree collapsing, bottom-up: the nodes one PLOC iteration created (one batch, a
// contiguous id range) have their children in earlier batches or among the primitives' leaves,
// so the host dispatches the batches in creation order. collapse._decide, operation for
// operation:
//   cost_leaf = (c_I · SA) · n,  cost_interior = ((c_T · SA) + C(left)) + C(right)
//   collapsible = n <= k (fixed leaf size k) or cost_leaf < cost_interior (adaptive)
#include "common.glsl"
#include "collapse_node.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 1) readonly buffer Children { int children[]; };
layout(std430, binding = 2) buffer Nodes { CollapseNode nodes[]; };
layout(std430, binding = 3) readonly buffer BatchRange { uint batch_range[]; };

uniform uint batch;
uniform uint c_t_bits;
uniform uint c_i_bits;
uniform uint max_leaf;  // 0: adaptive

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= batch_range[2u * batch + 1u]) return;
    int v = int(batch_range[2u * batch] + t);
    int l = children[2 * v], r = children[2 * v + 1];
    CollapseNode node = nodes[v];
    node.primitives = nodes[l].primitives + nodes[r].primitives;
    float area = node.area;
    precise float cost_leaf = (uintBitsToFloat(c_i_bits) * area) * float(node.primitives);
    precise float cost_interior = ((uintBitsToFloat(c_t_bits) * area) + nodes[l].cost) + nodes[r].cost;
    bool collapsible = max_leaf != 0u ? node.primitives <= max_leaf : cost_leaf < cost_interior;
    node.cost_leaf = cost_leaf;
    node.cost_interior = cost_interior;
    node.collapsible = collapsible ? 1u : 0u;
    node.cost = collapsible ? cost_leaf : cost_interior;
    nodes[v] = node;
}
