//! The model under the views, checked on the reference's own traces: the step list, the
//! recomputed distances (bit for bit equal to what the reference recorded), the window bound and
//! the tie rule of every nearest neighbour, and each node's place in the cluster arrays.

mod common;

use common::load;
use ploc_debugger::geometry::{distance, frame_scale};
use ploc_debugger::lineage::{Event, Lineage};
use ploc_debugger::steps::{Phase, Step, index_of, steps};

/// Both tie rules: copies-paper.trace is 64 copies of one triangle built with ties "paper", where
/// every distance ties and only the rule decides.
const FIXTURES: [&str; 6] = ["teaching.trace", "random.trace", "copies.trace", "teaching-seq.trace", "teaching-r2.trace", "copies-paper.trace"];

#[test]
fn step_lists_follow_the_shared_model() {
    for name in FIXTURES {
        let t = load(name);
        let s = steps(t.iterations(), t.collapse.is_some());
        assert_eq!(s.len(), 2 + 3 * t.iterations() + usize::from(t.collapse.is_some()), "{name}");
        assert_eq!(s[0], Step { phase: Phase::MortonCodes, iteration: None });
        assert_eq!(s[2], Step { phase: Phase::NearestNeighbours, iteration: Some(0) });
    }
    assert!(load("teaching.trace").collapse.is_some(), "the teaching fixture is built with adaptive leaves");
}

#[test]
fn recomputed_distances_equal_the_recorded_ones_bit_for_bit() {
    for name in FIXTURES {
        let t = load(name);
        let s = frame_scale(t.exponent);
        let mut checked = 0;
        for k in 0..t.iterations() {
            let it = t.iteration(k);
            for i in 0..it.len() {
                let (a, b) = (it.clusters[i] as usize, it.clusters[it.nn[i] as usize] as usize);
                let d = distance(t.node_lo[a], t.node_hi[a], t.node_lo[b], t.node_hi[b], s);
                assert_eq!(d.to_bits(), it.distance[i].to_bits(), "{name}: iteration {k}, slot {i}: {d} vs {}", it.distance[i]);
                // The chosen neighbour lies in the window |nn - i| <= r (and is not i itself), and is
                // the window's minimum under the trace's tie rule (docs/design.md, "Tie rules"), stated here on
                // its own: "paper" takes the lowest index; "robust" the nearer offset, then the
                // parity (even i prefers i+1, odd i prefers i-1).
                let r = t.config.radius_at(k);
                let nn = it.nn[i] as usize;
                assert!(nn != i && nn.abs_diff(i) <= r, "{name}: iteration {k}, slot {i}: nn {nn} is outside the window of radius {r}");
                let key = |j: usize| {
                    let c = it.clusters[j] as usize;
                    let dj = distance(t.node_lo[a], t.node_hi[a], t.node_lo[c], t.node_hi[c], s);
                    let parity = usize::from((i % 2 == 0) != (j > i));
                    match t.config.ties.as_str() {
                        "paper" => (dj.to_bits(), 0, 0, j),
                        _ => (dj.to_bits(), j.abs_diff(i), parity, 0),
                    }
                };
                let best = (i.saturating_sub(r)..(i + r + 1).min(it.len())).filter(|&j| j != i).min_by_key(|&j| key(j)).unwrap();
                assert_eq!(nn, best, "{name}: iteration {k}, slot {i}: the tie rule {} picks slot {best}", t.config.ties);
                checked += 1;
            }
        }
        assert!(checked > 0);
    }
}

#[test]
fn every_cluster_is_found_in_its_slot() {
    for name in FIXTURES {
        let t = load(name);
        let l = Lineage::new(&t);
        for k in 0..t.iterations() {
            for (i, &node) in t.iteration(k).clusters.iter().enumerate() {
                assert!(l.alive(node as usize, k), "{name}: node {node} at iteration {k}");
                assert_eq!(l.slot(&t, node as usize, k), Some(i), "{name}: node {node} at iteration {k}");
            }
        }
        assert_eq!(l.final_array, vec![0], "{name}: one cluster, the root, after the last compaction");
        assert_eq!(l.merged[0] as usize, t.iterations());
    }
}

#[test]
fn history_tells_creation_searches_and_merge() {
    let t = load("teaching.trace");
    let l = Lineage::new(&t);
    let k = t.iterations();
    for node in 1..t.node_count() {
        let h = l.history(&t, node);
        let searched = h.iter().filter(|e| matches!(e, Event::Searched { .. })).count();
        let alive = (l.merged[node] - l.created[node]) as usize;
        assert_eq!(searched, alive, "node {node} is searched in every iteration it is in");
        let merges: Vec<_> = h.iter().filter_map(|e| if let Event::Merged { iteration, parent, .. } = e { Some((*iteration, *parent)) } else { None }).collect();
        assert_eq!(merges, vec![(l.merged[node] as usize, l.parent[node])], "node {node}");
        if node < t.first_leaf() {
            assert!(matches!(h[0], Event::Created { left, right, .. } if left == t.left[node] && right == t.right[node]));
        } else {
            assert!(matches!(h[0], Event::Leaf { position, .. } if position == node - t.first_leaf()));
        }
        assert!(matches!(h.last(), Some(Event::Collapse { .. })));
        // Breakpoints on the node stop where it is made, where it finds its pair, where it merges.
        let touched = l.touching_steps(&t, node);
        let merge_step = index_of(Step { phase: Phase::MutualMerges, iteration: Some(l.merged[node] as usize) }, k);
        assert!(touched.contains(&merge_step) && touched.contains(&(merge_step - 1)));
    }
}

#[test]
fn holder_and_clusters_of_follow_the_tree() {
    let t = load("random.trace");
    let l = Lineage::new(&t);
    let leaf = t.first_leaf() + 17;
    for a in 0..=t.iterations() {
        let (holder, slot) = l.holder(&t, leaf, a).expect("a leaf is always inside some cluster");
        assert_eq!(l.array(&t, a)[slot] as usize, holder);
        let mut u = leaf;
        while u != holder {
            u = l.parent[u] as usize;
        }
    }
    // Before the root exists, its primitives are spread over every cluster of the array.
    for a in 0..t.iterations() {
        let mut parts = l.clusters_of(&t, 0, a, usize::MAX);
        parts.sort_unstable();
        let mut all: Vec<usize> = l.array(&t, a).iter().map(|&u| u as usize).collect();
        all.sort_unstable();
        assert_eq!(parts, all);
    }
}
