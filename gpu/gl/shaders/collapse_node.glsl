// Per binary node, what subtree collapsing (reference/spec/collapse.py) computes; the trace's
// collapse/* arrays are these fields. 40 bytes, std430.
#define STATE_INVALID 0u
#define STATE_INTERIOR 1u
#define STATE_LEAF 2u

struct CollapseNode {
    uint primitives;      // n(v)
    float area;           // SA(v), normalised frame
    float cost_leaf;      // (c_I · SA) · n
    float cost_interior;  // ((c_T · SA) + C(left)) + C(right); inf for a primitive's leaf
    float cost;           // C(v)
    uint collapsible;
    uint state;           // top-down: invalid, interior or leaf
    int start;            // first position of the subtree's primitives in left-to-right order
    int leaf_of;          // the final leaf containing this node, -1 above the leaves
    int new_id;           // index in the final BVH, -1 if invalid
};
