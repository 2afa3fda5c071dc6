"""PLOC Lab's visualizers. They render traces and never re-run the algorithm.

    steps.py       the step model every visualizer (and the egui debugger) walks
    views.py       the matplotlib views by name; scene2d, neighbours, compaction, collapse draw them
    stepper.py     a figure that steps with keys, a slider and a jump box (`ploc view`)
    notebook.py    `viz.view(trace)` in Jupyter
    animate.py     GIF / MP4 of the steps (`ploc animate`)
    pyvista3d.py   meshes coloured by cluster, BVH boxes at a depth, collapsed leaves (`ploc render`)
    rerun_export.py  a trace as a rerun recording (optional rerun-sdk)
    snapshots.py   the cluster picture `ploc demo` writes
"""


def view(trace, *args, **kwargs):
    """Step through a trace (a Trace or a path) in Jupyter or a window; see viz/notebook.py."""
    from ploc.viz.notebook import view as _view

    return _view(trace, *args, **kwargs)
