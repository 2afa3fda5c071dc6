// One slot of the cluster array: the cluster's box in the normalised frame (what the search and
// the merges compare) and its node id in the tree. 32 bytes, std430.
struct Cluster {
    float box[6];  // lo x, y, z, hi x, y, z
    int node;
    int unused;
};

vec3 cluster_lo(Cluster c) { return vec3(c.box[0], c.box[1], c.box[2]); }
vec3 cluster_hi(Cluster c) { return vec3(c.box[3], c.box[4], c.box[5]); }
Cluster make_cluster(vec3 lo, vec3 hi, int node) {
    return Cluster(float[6](lo.x, lo.y, lo.z, hi.x, hi.y, hi.z), node, 0);
}
