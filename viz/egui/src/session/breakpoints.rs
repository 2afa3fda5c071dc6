//! Breakpoints: stop at an iteration (its nearest-neighbour search), at the collapse, or wherever
//! a node is touched: the mutual merge that creates it (the sort for a leaf), the search that finds
//! its mutual pair, the merge that consumes it, and the collapse (lineage.rs `touching_steps`).

use std::collections::BTreeSet;

use crate::session::Run;
use crate::steps::Phase;

#[derive(Clone, Debug, Default)]
pub struct Breakpoints {
    pub nodes: BTreeSet<usize>,
    pub iterations: BTreeSet<usize>,
    pub collapse: bool,
    /// The steps touching one node, kept while playback asks about the same node step after step.
    touch_cache: Option<(usize, Vec<usize>)>,
}

impl Breakpoints {
    fn touching(&mut self, run: &Run, node: usize) -> &[usize] {
        if !matches!(&self.touch_cache, Some((n, _)) if *n == node) {
            self.touch_cache = Some((node, run.lineage.touching_steps(&run.trace, node)));
        }
        self.touch_cache.as_ref().map_or(&[], |(_, s)| s.as_slice())
    }

    /// Why step i of `run` stops playback, if a breakpoint holds there.
    pub fn why(&mut self, run: &Run, i: usize) -> Option<String> {
        let step = run.steps.get(i).copied()?;
        if step.phase == Phase::Collapse && self.collapse {
            return Some("breakpoint: the collapse".into());
        }
        if let (Phase::NearestNeighbours, Some(k)) = (step.phase, step.iteration) {
            if self.iterations.contains(&k) {
                return Some(format!("breakpoint: iteration {k}"));
            }
        }
        let nodes: Vec<usize> = self.nodes.iter().copied().collect();
        for node in nodes {
            if self.touching(run, node).contains(&i) {
                return Some(format!("breakpoint: node {node} is touched at {step}"));
            }
        }
        None
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty() && self.iterations.is_empty() && !self.collapse
    }
}
