// Workgroup reduction of BOUNDS uint values per invocation to their minima (the first
// BOUNDS_MIN of them) and maxima (the rest), raking like block_scan.glsl: RAKE_LANES
// invocations reduce a run each, then one reduces the run results. Three barriers. min and max
// are order-independent, so the result is deterministic. Called by every invocation.
#define RAKE_LANES 16u
#define RAKE_RUN (WG / RAKE_LANES)

shared uint bounds_shared[BOUNDS][WG];

void block_bounds(inout uint value[BOUNDS]) {
    uint t = gl_LocalInvocationID.x;
    for (uint b = 0u; b < BOUNDS; b++) bounds_shared[b][t] = value[b];
    barrier();
    if (t < RAKE_LANES) {
        for (uint b = 0u; b < BOUNDS; b++) {
            uint r = bounds_shared[b][t * RAKE_RUN];
            for (uint k = t * RAKE_RUN + 1u; k < (t + 1u) * RAKE_RUN; k++) {
                uint v = bounds_shared[b][k];
                r = b < BOUNDS_MIN ? (v < r ? v : r) : (v > r ? v : r);
            }
            bounds_shared[b][t * RAKE_RUN] = r;
        }
    }
    barrier();
    if (t == 0u) {
        for (uint b = 0u; b < BOUNDS; b++) {
            uint r = bounds_shared[b][0];
            for (uint lane = 1u; lane < RAKE_LANES; lane++) {
                uint v = bounds_shared[b][lane * RAKE_RUN];
                r = b < BOUNDS_MIN ? (v < r ? v : r) : (v > r ? v : r);
            }
            bounds_shared[b][0] = r;
        }
    }
    barrier();
    for (uint b = 0u; b < BOUNDS; b++) value[b] = bounds_shared[b][0];
}
