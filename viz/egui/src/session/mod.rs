//! The debugger's session, free of egui: one or two opened runs, the current step, the one
//! selection every view shares, playback, breakpoints, the view options, and what the last command
//! did. Views read a `&Session` and answer with a `Reply`; `Session::apply` is the only way the
//! session changes, so stepping, playback and breakpoints are tested here without a window.
//!
//! With two runs (A and B, e.g. the reference and a GPU build), steps follow A's step list and B
//! shows the same (name, iteration) when it has it; the first divergence is computed once at open
//! (diff.rs, the order of reference/spec/compare.py) and one action jumps there.

mod breakpoints;
mod playback;
mod reply;
mod run;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

pub use breakpoints::Breakpoints;
pub use playback::{Playback, SPEEDS};
pub use reply::{Action, Reply};
pub use run::Run;

use crate::diff::{Divergence, first_divergence};
use crate::steps::{self, Phase, Step, index_of};

/// How the views draw, set from the View panel (plain data; the views keep their own cameras).
#[derive(Clone, Debug, PartialEq)]
pub struct ViewOptions {
    /// The scene's projection, an index into its axis pairs (x–y, x–z, z–y).
    pub axes: usize,
    /// Bumped by "Fit": the scene refits its camera when this changes.
    pub fit: u32,
    pub arrows: bool,
    pub backdrop: bool,
    pub window: bool,
    /// The timeline's counts on a log10 axis (they fall from N to 1).
    pub timeline_log: bool,
    /// The node the collapse tree is drawn under.
    pub tree_focus: usize,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions { axes: 0, fit: 0, arrows: true, backdrop: true, window: true, timeline_log: true, tree_focus: 0 }
    }
}

pub struct Session {
    pub a: Option<Run>,
    pub b: Option<Run>,
    /// Why a trace could not be opened; shown in the window (and printed by main.rs).
    pub errors: Vec<String>,
    pub step: usize,
    pub selection: Option<usize>,
    pub playback: Playback,
    pub breakpoints: Breakpoints,
    /// Why playback stopped, or what the last command did.
    pub status: String,
    /// The last bad input (a step, node or iteration that does not exist), shown under the toolbar.
    pub problem: Option<String>,
    pub divergence: Option<Divergence>,
    pub view: ViewOptions,
}

impl Session {
    /// Open A (and B): a failure becomes a message in the window, never a panic.
    pub fn open(a: &Path, b: Option<&Path>) -> Session {
        let mut errors = Vec::new();
        let mut load = |p: &Path| match Run::open(p) {
            Ok(run) => Some(run),
            Err(e) => {
                errors.push(e.to_string());
                None
            }
        };
        let ra = load(a);
        let rb = b.and_then(&mut load);
        let mut s = Session::from_runs(ra, rb);
        if !errors.is_empty() {
            s = Session::from_runs(None, None);
            s.errors = errors;
        }
        s
    }

    pub fn from_runs(a: Option<Run>, b: Option<Run>) -> Session {
        let divergence = match (&a, &b) {
            (Some(a), Some(b)) => first_divergence(&a.trace, &b.trace),
            _ => None,
        };
        let status = match (&a, &b) {
            (Some(_), Some(_)) => match &divergence {
                Some(d) => format!("A and B diverge: {d}"),
                None => "A and B are identical, bit for bit, at every step".into(),
            },
            (Some(_), None) => "Right arrow steps forward, Shift+Right jumps an iteration, Space plays".into(),
            _ => String::new(),
        };
        let view = ViewOptions { axes: a.as_ref().map_or(0, Run::default_axes), ..ViewOptions::default() };
        Session {
            a,
            b,
            errors: Vec::new(),
            step: 0,
            selection: None,
            playback: Playback::default(),
            breakpoints: Breakpoints::default(),
            status,
            problem: None,
            divergence,
            view,
        }
    }

    /// Replace what is open by the trace(s) at these paths, keeping the playback speed.
    pub fn reopen(&mut self, a: &Path, b: Option<&Path>) {
        let speed = self.playback.speed;
        *self = Session::open(a, b);
        self.playback.speed = speed;
    }

    pub fn step_count(&self) -> usize {
        self.a.as_ref().map_or(0, |r| r.steps.len())
    }

    pub fn current(&self) -> Option<Step> {
        self.a.as_ref().and_then(|r| r.steps.get(self.step).copied())
    }

    pub fn iterations(&self) -> usize {
        self.a.as_ref().map_or(0, |r| r.trace.iterations())
    }

    pub fn at_start(&self) -> bool {
        self.step == 0
    }

    pub fn at_end(&self) -> bool {
        self.step + 1 >= self.step_count()
    }

    pub fn go_to(&mut self, i: usize) {
        self.step = i.min(self.step_count().saturating_sub(1));
    }

    pub fn step_by(&mut self, delta: i64) {
        let i = (self.step as i64 + delta).max(0) as usize;
        self.go_to(i);
    }

    /// The iteration the current step belongs to: -1 before the iterations, K after them.
    fn iteration_position(&self) -> i64 {
        match self.current() {
            Some(Step { iteration: Some(k), .. }) => k as i64,
            Some(Step { phase: Phase::Collapse, .. }) => self.iterations() as i64,
            _ => -1,
        }
    }

    /// Forward or back by whole iterations, landing on an iteration's nearest-neighbour search.
    pub fn iteration_by(&mut self, delta: i64) {
        let k = self.iteration_position() + delta;
        if k < 0 {
            self.go_to(if delta < 0 && self.step > 1 { 1 } else { 0 });
        } else if k as usize >= self.iterations() {
            self.go_to(self.step_count().saturating_sub(1));
        } else {
            self.jump_to_iteration(k as usize);
        }
    }

    pub fn jump_to_iteration(&mut self, k: usize) {
        let k = k.min(self.iterations().saturating_sub(1));
        if self.iterations() > 0 {
            self.go_to(index_of(Step { phase: Phase::NearestNeighbours, iteration: Some(k) }, self.iterations()));
        }
    }

    pub fn jump_to_step(&mut self, step: Step) -> Result<(), String> {
        let Some(run) = &self.a else { return Err("no trace is open".into()) };
        match run.find(step) {
            Some(i) => {
                self.go_to(i);
                Ok(())
            }
            None => Err(format!("step {step} is not in this trace ({} iterations)", run.trace.iterations())),
        }
    }

    /// Why step i stops playback, if a breakpoint holds there.
    pub fn breakpoint_at(&mut self, i: usize) -> Option<String> {
        let run = self.a.as_ref()?;
        self.breakpoints.why(run, i)
    }

    fn stopped_at(&self, why: &str) -> String {
        format!("stopped at {}: {why}", self.current().map(|s| s.to_string()).unwrap_or_default())
    }

    /// Run forward to the next step where a breakpoint holds (or to the end).
    pub fn continue_to_breakpoint(&mut self) {
        self.playback.set_playing(false);
        for i in self.step + 1..self.step_count() {
            if let Some(why) = self.breakpoint_at(i) {
                self.go_to(i);
                self.status = self.stopped_at(&why);
                return;
            }
        }
        self.go_to(self.step_count().saturating_sub(1));
        self.status = "no breakpoint ahead: stopped at the last step".into();
    }

    pub fn set_playing(&mut self, playing: bool) {
        self.playback.set_playing(playing && !self.at_end());
    }

    /// Advance playback to time `now` (seconds): one step each 1/speed, stopping at breakpoints.
    pub fn tick(&mut self, now: f64) {
        if !self.playback.due(now) {
            return;
        }
        self.step_by(1);
        if let Some(why) = self.breakpoint_at(self.step) {
            self.playback.set_playing(false);
            self.status = self.stopped_at(&why);
        } else if self.at_end() {
            self.playback.set_playing(false);
            self.status = "played to the last step".into();
        }
    }

    /// Jump to the first divergence of A and B and select the cluster it names.
    pub fn jump_to_divergence(&mut self) {
        let (Some(a), Some(d)) = (&self.a, &self.divergence) else { return };
        let i = d.step_index(&a.trace);
        let t = &a.trace;
        let node = d.index.and_then(|index| {
            let index = usize::try_from(index).ok()?;
            match (d.what.as_str(), d.iteration) {
                ("cluster", Some(k)) if k < t.iterations() => t.iteration(k).clusters.get(index).map(|&n| n as usize),
                ("node", _) if d.step == "collapse" => Some(index),
                ("position", _) => Some(t.first_leaf() + index),
                ("primitive", _) => t.order.iter().position(|&p| p as usize == index).map(|pos| t.first_leaf() + pos),
                _ => None,
            }
        });
        let node = node.filter(|&n| n < t.node_count());
        self.status = format!("at the first divergence: {d}");
        self.go_to(i);
        if node.is_some() {
            self.selection = node;
        }
        self.playback.set_playing(false);
    }

    pub fn node_count(&self) -> usize {
        self.a.as_ref().map_or(0, |r| r.trace.node_count())
    }

    pub fn select(&mut self, node: Option<usize>) {
        self.selection = node.filter(|&n| n < self.node_count());
    }

    /// Apply what the views answered, in order. Bad input sets `problem`; good input clears it.
    pub fn apply(&mut self, reply: Reply) {
        for action in reply.actions {
            self.apply_one(action);
        }
    }

    fn apply_one(&mut self, action: Action) {
        match action {
            Action::GoTo(i) => self.go_to(i),
            Action::StepBy(d) => self.step_by(d),
            Action::IterationBy(d) => self.iteration_by(d),
            Action::First => self.go_to(0),
            Action::Last => self.go_to(self.step_count().saturating_sub(1)),
            Action::SetPlaying(p) => self.set_playing(p),
            Action::SetSpeed(s) => self.playback.set_speed(s),
            Action::Continue => self.continue_to_breakpoint(),
            Action::JumpTo(text) => self.problem = steps::parse(&text).and_then(|s| self.jump_to_step(s)).err(),
            Action::JumpToDivergence => self.jump_to_divergence(),
            Action::Select(node) => self.select(node),
            Action::SelectTyped(text) => match text.trim().parse::<usize>() {
                Ok(n) if n < self.node_count() => {
                    self.select(Some(n));
                    self.problem = None;
                }
                _ => self.problem = Some(format!("no node {:?}: ids are 0 .. {}", text.trim(), self.node_count().saturating_sub(1))),
            },
            Action::AddNodeBreakpoint(text) => match text.trim().parse::<usize>() {
                Ok(n) if n < self.node_count() => {
                    self.breakpoints.nodes.insert(n);
                    self.problem = None;
                }
                _ => self.problem = Some(format!("no node {:?} to break on", text.trim())),
            },
            Action::AddIterationBreakpoint(text) => match text.trim().parse::<usize>() {
                Ok(k) if k < self.iterations() => {
                    self.breakpoints.iterations.insert(k);
                    self.problem = None;
                }
                _ => {
                    self.problem =
                        Some(format!("no iteration {:?}: the trace has 0 .. {}", text.trim(), self.iterations().saturating_sub(1)))
                }
            },
            Action::RemoveNodeBreakpoint(n) => {
                self.breakpoints.nodes.remove(&n);
            }
            Action::RemoveIterationBreakpoint(k) => {
                self.breakpoints.iterations.remove(&k);
            }
            Action::BreakAtCollapse(on) => self.breakpoints.collapse = on && self.a.as_ref().is_some_and(|r| r.trace.collapse.is_some()),
            Action::Open(a, b) => self.reopen(&a, b.as_deref()),
            Action::OpenTyped(text) => {
                let parts: Vec<PathBuf> = text.split_whitespace().map(PathBuf::from).collect();
                if let Some(a) = parts.first() {
                    self.reopen(a, parts.get(1).map(PathBuf::as_path));
                }
            }
            Action::SetView(v) => self.view = v,
        }
    }
}
