//! The step model, shared with the Python visualizers: a PLOC run is the sequence `morton_codes`,
//! `sort`, then per iteration k `nearest_neighbours`, `mutual_merges`, `compaction`, then `collapse`
//! when the trace holds collapse arrays (Algorithm 1 of Meister and Bittner 2018, then the subtree
//! collapse). A step is a name and an iteration (or none). The names are the project's one
//! vocabulary, `TRACE_STEPS` of reference/spec/steps.py, generated into schema.rs by `make schemas`
//! (tests/test_vocabulary.py holds the phases to it); the UI shows exactly these.

use std::fmt;

/// The trace's steps in run order: reference/spec/steps.py TRACE_STEPS (generated into schema.rs).
pub const STEP_NAMES: [&str; 6] = crate::schema::TRACE_STEPS;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    MortonCodes,
    Sort,
    NearestNeighbours,
    MutualMerges,
    Compaction,
    Collapse,
}

impl Phase {
    /// Every phase, in the order of STEP_NAMES.
    pub const ALL: [Phase; 6] = [Phase::MortonCodes, Phase::Sort, Phase::NearestNeighbours, Phase::MutualMerges, Phase::Compaction, Phase::Collapse];

    pub fn name(self) -> &'static str {
        STEP_NAMES[self as usize]
    }

    /// The phase spelled `name` (one of STEP_NAMES).
    pub fn from_name(name: &str) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Whether the step happens once per iteration of the loop (reference ITERATION_STEPS).
    pub fn per_iteration(self) -> bool {
        crate::schema::ITERATION_STEPS.contains(&self.name())
    }

    /// One line for the status bar: what the step does.
    pub fn what(self) -> &'static str {
        match self {
            Phase::MortonCodes => "Morton codes of the primitives' centroids, in the normalised frame",
            Phase::Sort => "primitives sorted by (Morton code, index): the first cluster array",
            Phase::NearestNeighbours => "each cluster picks its nearest neighbour within radius r",
            Phase::MutualMerges => "mutual pairs merge into new nodes (at the lower slot)",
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
    let mut out = vec![Step { phase: Phase::MortonCodes, iteration: None }, Step { phase: Phase::Sort, iteration: None }];
    for k in 0..iterations {
        for phase in [Phase::NearestNeighbours, Phase::MutualMerges, Phase::Compaction] {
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
        (Phase::MortonCodes, _) => 0,
        (Phase::Sort, _) => 1,
        (Phase::NearestNeighbours, Some(k)) => 2 + 3 * k,
        (Phase::MutualMerges, Some(k)) => 3 + 3 * k,
        (Phase::Compaction, Some(k)) => 4 + 3 * k,
        (_, _) => 2 + 3 * iterations,
    }
}


/// Parse a step as the Python visualizers write it: `morton_codes`, `sort`, `collapse` or
/// `NAME:K` (`mutual_merges:3`); a bare integer K means `nearest_neighbours:K`.
pub fn parse(text: &str) -> Result<Step, String> {
    let text = text.trim();
    if let Ok(k) = text.parse::<usize>() {
        return Ok(Step { phase: Phase::NearestNeighbours, iteration: Some(k) });
    }
    let (name, k) = text.split_once(':').map_or((text, None), |(n, k)| (n, Some(k)));
    let Some(phase) = Phase::from_name(name.trim()) else {
        return Err(format!("unknown step {text:?}: expected one of {}", STEP_NAMES.join(", ")));
    };
    match (phase.per_iteration(), k) {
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
                "morton_codes",
                "sort",
                "iteration 0 · nearest_neighbours",
                "iteration 0 · mutual_merges",
                "iteration 0 · compaction",
                "iteration 1 · nearest_neighbours",
                "iteration 1 · mutual_merges",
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
        assert_eq!(parse("mutual_merges:3"), Ok(Step { phase: Phase::MutualMerges, iteration: Some(3) }));
        assert_eq!(parse("4"), Ok(Step { phase: Phase::NearestNeighbours, iteration: Some(4) }));
        assert_eq!(parse("collapse"), Ok(Step { phase: Phase::Collapse, iteration: None }));
        assert_eq!(parse("morton_codes"), Ok(Step { phase: Phase::MortonCodes, iteration: None }));
        assert!(parse("mutual_merges").unwrap_err().contains("needs an iteration"));
        assert!(parse("sort:2").unwrap_err().contains("has no iteration"));
        // The old spellings are gone: one vocabulary.
        for old in ["merge:1", "search:0", "morton"] {
            assert!(parse(old).unwrap_err().contains("unknown step"), "{old}");
        }
        for (phase, name) in Phase::ALL.iter().zip(STEP_NAMES) {
            assert_eq!(phase.name(), name);
            assert_eq!(Phase::from_name(name), Some(*phase));
        }
    }
}
