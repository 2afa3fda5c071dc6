"""PLOC Lab's visualizers. They render traces and never re-run the algorithm.

    steps.py       the step model every visualizer (and the egui debugger) walks, in the names of
                   ploc.reference.spec.steps (morton_codes, sort, nearest_neighbours, ...)
    views.py       the matplotlib views by name, and the layout of several at one step
    window.py      the cluster array as a strip: the window i-r .. i+r, arcs to nearest neighbours
    codes.py       a Morton code's x, y, z bits interleaving, and the Z curve over the scene
    tree.py        the dendrogram growing iteration by iteration, and the collapse on the tree
    scene2d, neighbours, compaction, collapse   the other views (scene, curve, candidates, arrows,
                   merges, compaction, costs)
    stepper.py     a figure that steps with keys, a slider and a jump box (`ploc view`)
    notebook.py    `viz.view(trace)` in Jupyter
    animate.py     GIF / MP4 of the steps (`ploc animate`); the docs' steppers use the same views
                   (docs/tools/stepper.py)
    pyvista3d.py   meshes coloured by cluster, BVH boxes at a depth, collapsed leaves (`ploc render`)
    rerun_export.py  a trace as a rerun recording (optional rerun-sdk)
    snapshots.py   the cluster picture `ploc demo` writes
"""


def view(trace, *args, **kwargs):
    """Step through a trace (a Trace or a path) in Jupyter or a window; see viz/notebook.py."""
    from ploc.viz.notebook import view as _view

    return _view(trace, *args, **kwargs)
