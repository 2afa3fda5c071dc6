//! Where each node of the binary tree lives during the run: which merge created it, the slot it
//! holds in every cluster array it belongs to, and the merge that ends it. The views and the
//! inspector use this to link one selection across steps (a cluster is a node id in a slot).
//!
//! Cluster arrays are indexed a = 0 .. K: a < K is iteration a's array (iterations/clusters), a = K
//! the one-cluster array after the last compaction (the root). A node created by the merge of
//! iteration c is in arrays c+1 ..= m, where m is the iteration that merges it into its parent.
//! A trace from a buggy build may break these rules; every lookup here is checked, so such a trace
//! shows wrong pictures but never crashes the debugger.

use crate::trace::Trace;

#[derive(Clone, Debug)]
pub struct Lineage {
    pub parent: Vec<i32>,
    /// The iteration whose merge created the node; -1 for the N leaves.
    pub created: Vec<i32>,
    /// The slot of that merge (the lower slot of the mutual pair); the Morton position for leaves.
    pub created_slot: Vec<i32>,
    /// The iteration whose merge consumed the node; K for the root (it is never merged).
    pub merged: Vec<i32>,
    /// The node ids of the array after the last compaction (one cluster, the root, in a sound trace).
    pub final_array: Vec<i32>,
}

/// One line of a node's history, in run order.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    Leaf { primitive: i32, position: usize, code: u64 },
    Created { iteration: usize, slot: usize, left: i32, right: i32 },
    Searched { iteration: usize, slot: usize, nn_slot: usize, nn_node: i32, distance: f32, mutual: bool },
    Merged { iteration: usize, slot: usize, partner: i32, parent: i32 },
    Moved { iteration: usize, from: usize, to: usize },
    Collapse { state: u8, collapsible: bool, cost: f32, new_id: i32 },
}

impl Lineage {
    pub fn new(t: &Trace) -> Lineage {
        let m = t.node_count();
        let k = t.iterations();
        let mut parent = vec![-1i32; m];
        for p in 0..m {
            for c in [t.left[p], t.right[p]] {
                if c >= 0 {
                    parent[c as usize] = p as i32;
                }
            }
        }
        let mut created = vec![-1i32; m];
        let mut created_slot = vec![-1i32; m];
        for (i, slot) in created_slot.iter_mut().enumerate().skip(t.first_leaf()) {
            *slot = (i - t.first_leaf()) as i32;
        }
        for it in 0..k {
            for (slot, &node) in t.iteration(it).new_node.iter().enumerate() {
                if node >= 0 {
                    created[node as usize] = it as i32;
                    created_slot[node as usize] = slot as i32;
                }
            }
        }
        let merged = (0..m)
            .map(|u| match parent[u] {
                -1 => k as i32,
                p => created[p as usize],
            })
            .collect();
        let final_array = match k {
            0 => vec![0],
            _ => {
                let last = t.iteration(k - 1);
                let mut out = Vec::new();
                for i in 0..last.len() {
                    if last.next_position[i] >= 0 {
                        out.push(if last.new_node[i] >= 0 { last.new_node[i] } else { last.clusters[i] });
                    }
                }
                out
            }
        };
        Lineage { parent, created, created_slot, merged, final_array }
    }

    pub fn is_leaf(&self, t: &Trace, node: usize) -> bool {
        node >= t.first_leaf()
    }

    /// The node ids of cluster array a (0 ..= K).
    pub fn array<'a>(&'a self, t: &'a Trace, a: usize) -> &'a [i32] {
        if a < t.iterations() { t.iteration(a).clusters } else { &self.final_array }
    }

    pub fn alive(&self, node: usize, a: usize) -> bool {
        node < self.created.len() && (self.created[node] as i64) < a as i64 && a as i64 <= self.merged[node] as i64
    }

    /// The slot of `node` in cluster array a, following the compaction's next_position from the
    /// slot where the node entered; None when the node is not in that array.
    pub fn slot(&self, t: &Trace, node: usize, a: usize) -> Option<usize> {
        if !self.alive(node, a) {
            return None;
        }
        let start = (self.created[node] + 1) as usize;
        let mut s = if self.created[node] < 0 {
            self.created_slot[node] as i64
        } else {
            let c = self.created[node] as usize;
            t.next_position[t.offsets[c] + self.created_slot[node] as usize] as i64
        };
        for it in start..a {
            if s < 0 || s as usize >= t.cluster_count(it) {
                break;
            }
            s = t.iteration(it).next_position[s as usize] as i64;
        }
        let array = self.array(t, a);
        match usize::try_from(s).ok().filter(|&s| array.get(s) == Some(&(node as i32))) {
            Some(s) => Some(s),
            // A broken trace: look the node up directly.
            None => array.iter().position(|&v| v == node as i32),
        }
    }

    /// The cluster of array a that holds `node`: itself, or the ancestor it was merged into;
    /// None while the node is not created yet. Returns (cluster node id, slot).
    pub fn holder(&self, t: &Trace, node: usize, a: usize) -> Option<(usize, usize)> {
        if node >= self.created.len() || (self.created[node] as i64) >= a as i64 {
            return None;
        }
        let u = *self.clusters_of(t, node, a, 1).first()?;
        Some((u, self.slot(t, u, a)?))
    }

    /// The clusters of array a that make up `node`: itself when alive, its ancestor when it was
    /// already merged, its descendants in that array when it was not created yet.
    pub fn clusters_of(&self, t: &Trace, node: usize, a: usize, limit: usize) -> Vec<usize> {
        if node >= self.created.len() {
            return vec![];
        }
        if self.alive(node, a) {
            return vec![node];
        }
        if (self.merged[node] as i64) < a as i64 {
            let mut u = node;
            for _ in 0..self.created.len() {
                if self.alive(u, a) {
                    return vec![u];
                }
                match self.parent[u] {
                    -1 => break,
                    p => u = p as usize,
                }
            }
            return vec![];
        }
        let mut out = Vec::new();
        let mut stack = vec![node];
        // A sound tree visits each node once; the budget also ends a cycle in a broken trace.
        let mut budget = 2 * self.created.len();
        while let Some(u) = stack.pop() {
            budget = budget.saturating_sub(1);
            if out.len() >= limit || budget == 0 {
                break;
            }
            if self.alive(u, a) {
                out.push(u);
            } else if (self.created[u] as i64) >= a as i64 {
                for c in [t.right[u], t.left[u]] {
                    if c >= 0 {
                        stack.push(c as usize);
                    }
                }
            }
        }
        out
    }

    /// The node's history: how it came to be, each search it took part in, its merge, the collapse.
    pub fn history(&self, t: &Trace, node: usize) -> Vec<Event> {
        let mut out = Vec::new();
        if node >= self.created.len() {
            return out;
        }
        if self.is_leaf(t, node) {
            let position = node - t.first_leaf();
            let primitive = t.order[position];
            out.push(Event::Leaf { primitive, position, code: t.codes[primitive as usize] });
        } else if self.created[node] >= 0 {
            let c = self.created[node] as usize;
            out.push(Event::Created { iteration: c, slot: self.created_slot[node] as usize, left: t.left[node], right: t.right[node] });
        }
        let first = (self.created[node] + 1).max(0) as usize;
        let last = (self.merged[node].max(-1) as usize).min(t.iterations().saturating_sub(1));
        for it in first..t.iterations().min(last + 1) {
            let Some(slot) = self.slot(t, node, it) else { continue };
            let iter = t.iteration(it);
            let nn_slot = iter.nn[slot] as usize;
            let mutual = iter.is_mutual(slot);
            out.push(Event::Searched {
                iteration: it,
                slot,
                nn_slot,
                nn_node: iter.clusters[nn_slot],
                distance: iter.distance[slot],
                mutual,
            });
            if mutual && self.merged[node] as usize == it {
                let parent = self.parent[node];
                out.push(Event::Merged { iteration: it, slot, partner: iter.clusters[nn_slot], parent });
            } else if iter.next_position[slot] >= 0 {
                out.push(Event::Moved { iteration: it, from: slot, to: iter.next_position[slot] as usize });
            }
        }
        if let Some(c) = &t.collapse {
            out.push(Event::Collapse { state: c.state[node], collapsible: c.collapsible[node] != 0, cost: c.cost[node], new_id: c.new_id[node] });
        }
        out
    }

    /// The step indices (steps::steps order) that touch `node`: the merge that creates it, the
    /// search that finds its mutual pair and the merge that consumes it, and the collapse.
    pub fn touching_steps(&self, t: &Trace, node: usize) -> Vec<usize> {
        use crate::steps::{Phase, Step, index_of};
        let k = t.iterations();
        let mut out = Vec::new();
        if node >= self.created.len() {
            return out;
        }
        let at = |phase, it: usize| index_of(Step { phase, iteration: Some(it) }, k);
        if self.created[node] >= 0 {
            out.push(at(Phase::MutualMerges, self.created[node] as usize));
        } else {
            out.push(index_of(Step { phase: Phase::Sort, iteration: None }, k));
        }
        if (self.merged[node] as usize) < k {
            out.push(at(Phase::NearestNeighbours, self.merged[node] as usize));
            out.push(at(Phase::MutualMerges, self.merged[node] as usize));
        }
        if t.collapse.is_some() {
            out.push(index_of(Step { phase: Phase::Collapse, iteration: None }, k));
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}
