"""PLOC Lab's visualizers. They render traces and never re-run the algorithm."""
