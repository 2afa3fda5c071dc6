//! The step model, shared with the Python visualizer (viz/steps.py): a PLOC run is the sequence
//! `morton`, `sort`, then per iteration k `search`, `merge`, `compaction`, then `collapse` when
//! the trace holds collapse arrays. A step is a name and an iteration (or none). The names are the
//! paper's and the trace's; the UI shows exactly these.

use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    Morton,
    Sort,
    Search,
    Merge,
    Compaction,
    Collapse,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Morton => "morton",
            Phase::Sort => "sort",
            Phase::Search => "search",
            Phase::Merge => "merge",
            Phase::Compaction => "compaction",
            Phase::Collapse => "collapse",
        }
    }

    /// One line for the status bar: what the step does.
    pub fn what(self) -> &'static str {
        match self {
            Phase::Morton => "Morton codes of the primitives' centroids, in the normalised frame",
            Phase::Sort => "primitives sorted by (Morton code, index): the first cluster array",
            Phase::Search => "each cluster picks its nearest neighbour within radius r",
            Phase::Merge => "mutual pairs merge into new nodes (at the lower slot)",
            Phase::Compaction => "emptied slots are removed; survivors keep their order",
            Phase::Collapse => "bottom-up SAH costs decide which subtrees become leaves",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Step {
    pub phase: Phase,
    pub iteration: Option<usize>,
}

impl fmt::Display for Step {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.iteration {
            Some(k) => write!(f, "iteration {k} · {}", self.phase.name()),
            None => f.write_str(self.phase.name()),
        }
    }
}

/// Every step of a run with `iterations` iterations, in order.
pub fn steps(iterations: usize, has_collapse: bool) -> Vec<Step> {
    let mut out = vec![Step { phase: Phase::Morton, iteration: None }, Step { phase: Phase::Sort, iteration: None }];
    for k in 0..iterations {
        for phase in [Phase::Search, Phase::Merge, Phase::Compaction] {
            out.push(Step { phase, iteration: Some(k) });
        }
    }
    if has_collapse {
        out.push(Step { phase: Phase::Collapse, iteration: None });
    }
    out
}

/// The index of `step` in `steps(iterations, ..)`.
pub fn index_of(step: Step, iterations: usize) -> usize {
    match (step.phase, step.iteration) {
        (Phase::Morton, _) => 0,
        (Phase::Sort, _) => 1,
        (Phase::Search, Some(k)) => 2 + 3 * k,
        (Phase::Merge, Some(k)) => 3 + 3 * k,
        (Phase::Compaction, Some(k)) => 4 + 3 * k,
        (_, _) => 2 + 3 * iterations,
    }
}


/// Parse a step as viz/steps.py writes it: `morton`, `sort`, `collapse` or `NAME:K` (`merge:3`);
/// a bare integer K means `search:K`.
pub fn parse(text: &str) -> Result<Step, String> {
    let text = text.trim();
    if let Ok(k) = text.parse::<usize>() {
        return Ok(Step { phase: Phase::Search, iteration: Some(k) });
    }
    let (name, k) = text.split_once(':').map_or((text, None), |(n, k)| (n, Some(k)));
    let phase = match name {
        "morton" => Phase::Morton,
        "sort" => Phase::Sort,
        "search" => Phase::Search,
        "merge" => Phase::Merge,
        "compaction" => Phase::Compaction,
        "collapse" => Phase::Collapse,
        _ => return Err(format!("unknown step {text:?}: expected morton, sort, search, merge, compaction or collapse")),
    };
    let per_iteration = matches!(phase, Phase::Search | Phase::Merge | Phase::Compaction);
    match (per_iteration, k) {
        (true, Some(k)) => k
            .trim()
            .parse::<usize>()
            .map(|k| Step { phase, iteration: Some(k) })
            .map_err(|_| format!("step {name} needs an iteration, e.g. {name}:0")),
        (true, None) => Err(format!("step {name} needs an iteration, e.g. {name}:0")),
        (false, None) => Ok(Step { phase, iteration: None }),
        (false, Some(_)) => Err(format!("step {name} has no iteration (got {text:?})")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_and_names() {
        let s = steps(2, true);
        let names: Vec<String> = s.iter().map(ToString::to_string).collect();
        assert_eq!(
            names,
            [
                "morton",
                "sort",
                "iteration 0 · search",
                "iteration 0 · merge",
                "iteration 0 · compaction",
                "iteration 1 · search",
                "iteration 1 · merge",
                "iteration 1 · compaction",
                "collapse"
            ]
        );
        for (i, step) in s.iter().enumerate() {
            assert_eq!(index_of(*step, 2), i);
        }
        assert_eq!(steps(0, false).len(), 2);
    }

    #[test]
    fn parses_the_python_spelling() {
        assert_eq!(parse("merge:3"), Ok(Step { phase: Phase::Merge, iteration: Some(3) }));
        assert_eq!(parse("4"), Ok(Step { phase: Phase::Search, iteration: Some(4) }));
        assert_eq!(parse("collapse"), Ok(Step { phase: Phase::Collapse, iteration: None }));
        assert!(parse("merge").unwrap_err().contains("needs an iteration"));
        assert!(parse("sort:2").unwrap_err().contains("has no iteration"));
        assert!(parse("split:1").unwrap_err().contains("unknown step"));
    }
}
