#version 430
// Step 5d, subtree collapsing, compaction input: per node (kept, primitives if a leaf). One
// exclusive scan over these in node order gives each kept node its new index (the root stays 0)
// and each final leaf the start of its primitive range.
#include "common.glsl"
#include "collapse_node.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 2) readonly buffer Nodes { CollapseNode nodes[]; };
layout(std430, binding = 4) writeonly buffer Flags { uvec2 flags[]; };

uniform uint m;

void main() {
    uint v = gl_GlobalInvocationID.x;
    if (v >= m) return;
    uint state = nodes[v].state;
    flags[v] = uvec2(state != STATE_INVALID ? 1u : 0u, state == STATE_LEAF ? nodes[v].primitives : 0u);
}
