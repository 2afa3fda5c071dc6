"""`ploc bench`: run time against error, measured side by side in one run.

Scenes x methods x repeats: PLOC over a range of radii and both leaf modes (and the
option variants: a growing radius, extended Morton codes), every other registered PLOC execution, the
baselines (LBVH, full-sweep SAH, exact agglomerative clustering on small scenes; the paper's
HLBVH, ATRBVH, AAC-fast and AAC-HQ; PLOC's successor H-PLOC) and Embree at
low, medium and high quality. Each method's tree is validated, costed (SAH, ray-cast cost from
the traversal, Morton-window error for PLOC) and its hits checked against Embree's on every ray;
times are medians of the repeats. Output: a table, a JSON file and matplotlib plots.

    methods.py   what is measured, one Method per row of the table
    machine.py   where it was measured (CPU, cores, threads), printed on every output
    engine.py    the measurement loop
    image.py     time to image: build plus a low and a high ray budget
    report.py    the terminal table and the JSON file
    paper.py     the PLOC paper's comparison table (SAH, build time, time to image per scene)
    plots.py     build time against SAH and ray cost (Pareto fronts), SAH cost against r
"""
