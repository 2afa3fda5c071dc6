// Exclusive prefix scan of one uvec2 per invocation across a workgroup of WG invocations.
// A raking scan in shared memory: RAKE_LANES invocations each scan a run of RAKE_RUN values
// serially, one invocation scans the RAKE_LANES run sums, then everyone adds its run's offset.
// Four barriers, where a Hillis-Steele scan needs 2 log2(WG) = 16 (barriers are what costs on
// a CPU driver such as llvmpipe, and no subgroup operations are needed). Integer sums, so the
// result is exact and deterministic. Must be called by every invocation of the workgroup.
//
//   values  3 1 4 1 | 5 9 2 6 | ...     runs of RAKE_RUN values, one per raking lane
//   runs    0 3 4 8 | 0 5 14 16 | ...   each run scanned on its own: run sums 9, 22, ...
//   offsets 0       | 9         | ...   the run sums scanned by one invocation
#define RAKE_LANES 16u
#define RAKE_RUN (WG / RAKE_LANES)

shared uvec2 scan_shared[WG];
shared uvec2 rake_offsets[RAKE_LANES];
shared uvec2 rake_total;

uvec2 block_exclusive_scan(uvec2 value, out uvec2 block_total) {
    uint t = gl_LocalInvocationID.x;
    scan_shared[t] = value;
    barrier();
    if (t < RAKE_LANES) {
        uvec2 sum = uvec2(0u);
        for (uint k = t * RAKE_RUN; k < (t + 1u) * RAKE_RUN; k++) {
            uvec2 v = scan_shared[k];
            scan_shared[k] = sum;
            sum += v;
        }
        rake_offsets[t] = sum;
    }
    barrier();
    if (t == 0u) {
        uvec2 sum = uvec2(0u);
        for (uint lane = 0u; lane < RAKE_LANES; lane++) {
            uvec2 v = rake_offsets[lane];
            rake_offsets[lane] = sum;
            sum += v;
        }
        rake_total = sum;
    }
    barrier();
    uvec2 before = scan_shared[t] + rake_offsets[t / RAKE_RUN];
    block_total = rake_total;
    barrier();  // the shared arrays may be reused right after
    return before;
}
