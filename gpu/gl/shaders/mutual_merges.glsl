// Step 4b, mutual merges (sequential.merges_at): slots i and nn(i) are a mutual pair when
// nn(nn(i)) == i; the lower slot merges (and will hold the new node), the upper one is emptied.
// Returns (merging, kept) as 0/1 counts, the two flags the prefix scans run over.
uvec2 merge_flags(int i, int c) {
    if (i >= c) return uvec2(0u);
    int j = nn[i];
    bool mutual = nn[j] == i;
    return uvec2(mutual && i < j ? 1u : 0u, mutual && i > j ? 0u : 1u);
}
