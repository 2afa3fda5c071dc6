#version 430
// Step 3c, sort: the sorted primitives are the first clusters. The i-th primitive in Morton order
// becomes leaf node N-1+i (its box in input coordinates) and cluster slot i (its box in the
// normalised frame), as in reference/spec/sequential.py.
#include "common.glsl"
#include "cluster.glsl"
layout(local_size_x = WG) in;

layout(std430, binding = 0) readonly buffer Order { uint order[]; };
layout(std430, binding = 1) readonly buffer Boxes { float boxes[]; };
layout(std430, binding = 2) readonly buffer FrameBoxes { float frame_boxes[]; };
layout(std430, binding = 3) writeonly buffer NodeBoxes { float node_boxes[]; };  // (2N-1, 2, 3)
layout(std430, binding = 4) writeonly buffer Children { int children[]; };       // (2N-1, 2)
layout(std430, binding = 5) writeonly buffer ClustersOut { Cluster clusters_out[]; };

uniform uint n;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= n) return;
    uint p = order[i];
    uint node = n - 1u + i;
    Cluster c;
    for (uint a = 0u; a < 6u; a++) {
        node_boxes[6u * node + a] = boxes[6u * p + a];
        c.box[a] = frame_boxes[6u * p + a];
    }
    children[2u * node] = -1;
    children[2u * node + 1u] = -1;
    c.node = int(node);
    c.unused = 0;
    clusters_out[i] = c;
}
