"""Lesson 12's capstone: write the whole PLOC loop, from the Morton codes to the root.

`ploc_loop(frame_boxes, config, log)` gets the N primitives' boxes in the normalised frame
(tuples lx, ly, lz, hx, hy, hz of float32) and reports to `log` (given.Log):

  1. log.morton(frame, codes, order): the frame from morton_frame(frame_boxes, config), each
     primitive's morton_code, and the primitive indices sorted by (code, index);
  2. then, until one cluster is left, one iteration at a time: the nearest neighbour of every
     slot in its window (config.radius_at(k) for iteration k, config.ties "robust" or "paper"),
     the mutual merges (log.merge(node, left, right) for each new node: N - 1 interior nodes in
     all, ids from N - 2 down to the root 0, given in slot order), the compaction, and
     log.iteration(clusters, nn, distance, new_node, next_position).

The leaves are nodes N - 1 .. 2N - 2: the sorted primitive at position p is node N - 1 + p, and
the first cluster array is those leaves in sorted order. A node's box is the union of its
children's. Check it with `ploc lesson check 12 THIS_FILE` (add --open to open the first
difference in ploc view).
"""

from __future__ import annotations

from ploc.lessons.lesson12_capstone.given import distance, morton_code, morton_frame, union  # noqa: F401


def ploc_loop(frame_boxes, config, log) -> None:
    raise NotImplementedError("write the PLOC loop here")
