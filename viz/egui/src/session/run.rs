//! One opened trace with what the views derive from it once: the lineage of every node, the step
//! list, the scene's bounds and the per-iteration merge counts (the timeline and the panel show
//! them). Nothing here knows about egui.

use std::path::Path;
use std::time::Instant;

use crate::lineage::Lineage;
use crate::steps::{Phase, Step, index_of, steps};
use crate::trace::{Trace, TraceError};

pub struct Run {
    pub trace: Trace,
    pub lineage: Lineage,
    pub steps: Vec<Step>,
    pub load_seconds: f64,
    /// The scene's bounds (all primitives' boxes), for fitting the 2D view.
    pub bounds: ([f32; 3], [f32; 3]),
    /// Per iteration: merges, and slots in mutual pairs.
    pub merges: Vec<usize>,
    pub mutual: Vec<usize>,
}

impl Run {
    pub fn open(path: &Path) -> Result<Run, TraceError> {
        let start = Instant::now();
        let trace = Trace::load(path)?;
        Ok(Run::from_trace(trace, start))
    }

    pub fn from_trace(trace: Trace, start: Instant) -> Run {
        let lineage = Lineage::new(&trace);
        let steps = steps(trace.iterations(), trace.collapse.is_some());
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for i in trace.first_leaf()..trace.node_count() {
            for k in 0..3 {
                lo[k] = lo[k].min(trace.node_lo[i][k]);
                hi[k] = hi[k].max(trace.node_hi[i][k]);
            }
        }
        let k = trace.iterations();
        let merges = (0..k).map(|i| trace.iteration(i).new_node.iter().filter(|&&n| n >= 0).count()).collect();
        let mutual = (0..k)
            .map(|i| {
                let it = trace.iteration(i);
                (0..it.len()).filter(|&j| it.is_mutual(j)).count()
            })
            .collect();
        Run { trace, lineage, steps, load_seconds: start.elapsed().as_secs_f64(), bounds: (lo, hi), merges, mutual }
    }

    /// The index of `step` in this run's steps, if it has that step.
    pub fn find(&self, step: Step) -> Option<usize> {
        let i = index_of(step, self.trace.iterations());
        (self.steps.get(i) == Some(&step)).then_some(i)
    }

    /// Which cluster array a step shows (lineage.rs numbering): the sorted primitives for the Morton
    /// codes and the sort, iteration k's for its nearest neighbours and mutual merges, the next one
    /// for its compaction, the last for the collapse.
    pub fn array_of(&self, step: Step) -> usize {
        match (step.phase, step.iteration) {
            (Phase::NearestNeighbours | Phase::MutualMerges, Some(k)) => k,
            (Phase::Compaction, Some(k)) => k + 1,
            (Phase::Collapse, _) => self.trace.iterations(),
            _ => 0,
        }
    }

    pub fn label(&self) -> String {
        let name = self.trace.path.file_name().map_or_else(|| self.trace.path.display().to_string(), |n| n.to_string_lossy().into());
        format!("{name} ({})", self.trace.execution)
    }

    /// The projection (index into the scene's axis pairs) that shows the two widest axes.
    pub fn default_axes(&self) -> usize {
        let (lo, hi) = self.bounds;
        let ext: Vec<f32> = (0..3).map(|k| hi[k] - lo[k]).collect();
        let flat = (0..3).min_by(|&a, &b| ext[a].total_cmp(&ext[b])).unwrap_or(2);
        match flat {
            0 => 2,
            1 => 1,
            _ => 0,
        }
    }
}
