//! The debugger's state and its stepping: one or two opened runs, the current step, the one
//! selection every view shares, playback and breakpoints. `Debugger::ui` lays the views out; the
//! window (main.rs) and the headless tests (egui_kittest) both drive this same function.
//!
//! With two runs (A and B, e.g. the reference and a GPU build), steps follow A's step list and B
//! shows the same (name, iteration) when it has it; the first divergence is computed once at open
//! (diff.rs, the order of reference/compare.py) and one button jumps there.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use egui::{Color32, RichText};

use crate::diff::{Divergence, first_divergence};
use crate::lineage::Lineage;
use crate::steps::{Phase, Step, index_of, steps};
use crate::trace::{Trace, TraceError};
use crate::views::{inspector, scene, strip, timeline, tree};

/// One opened trace with what the views derive from it once.
pub struct Run {
    pub trace: Trace,
    pub lineage: Lineage,
    pub steps: Vec<Step>,
    pub load_seconds: f64,
    /// The scene's bounds (all primitives' boxes), for fitting the 2D view.
    pub bounds: ([f32; 3], [f32; 3]),
    /// Per iteration: merges, and slots in mutual pairs (the timeline and the panel show them).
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

    /// Which cluster array a step shows (lineage.rs numbering): the sorted primitives for morton
    /// and sort, iteration k's for search and merge, the next one for compaction, the last for collapse.
    pub fn array_of(&self, step: Step) -> usize {
        match (step.phase, step.iteration) {
            (Phase::Search | Phase::Merge, Some(k)) => k,
            (Phase::Compaction, Some(k)) => k + 1,
            (Phase::Collapse, _) => self.trace.iterations(),
            _ => 0,
        }
    }

    pub fn label(&self) -> String {
        let name = self.trace.path.file_name().map_or_else(|| self.trace.path.display().to_string(), |n| n.to_string_lossy().into());
        format!("{name} ({})", self.trace.execution)
    }
}

#[derive(Clone, Debug, Default)]
pub struct Breakpoints {
    pub nodes: BTreeSet<usize>,
    pub iterations: BTreeSet<usize>,
    pub collapse: bool,
}

/// What the views tell the debugger after a frame.
#[derive(Clone, Copy, Debug, Default)]
pub struct Reply {
    pub select: Option<usize>,
    pub goto: Option<usize>,
}

impl Reply {
    pub fn merge(&mut self, other: Reply) {
        self.select = other.select.or(self.select);
        self.goto = other.goto.or(self.goto);
    }
}

pub struct Debugger {
    pub a: Option<Run>,
    pub b: Option<Run>,
    /// Why a trace could not be opened; shown in the window (and printed by main.rs).
    pub errors: Vec<String>,
    pub step: usize,
    pub selection: Option<usize>,
    pub playing: bool,
    /// Steps per second while playing.
    pub speed: f32,
    next_due: Option<f64>,
    pub breakpoints: Breakpoints,
    /// Why playback stopped, or what the last command did.
    pub status: String,
    pub divergence: Option<Divergence>,
    pub scene: scene::SceneState,
    pub strip: strip::StripState,
    pub timeline: timeline::TimelineState,
    pub tree: tree::TreeState,
    pub inputs: inspector::Inputs,
    /// Seconds of CPU the last frame took (from eframe), for the status bar.
    pub frame_seconds: Option<f32>,
    /// Show open and frame times in the status bar (off for image snapshots, which must not vary).
    pub show_timings: bool,
    touch_cache: Option<(usize, Vec<usize>)>,
}

impl Debugger {
    /// Open A (and B): a failure becomes a message in the window, never a panic.
    pub fn open(a: &Path, b: Option<&Path>) -> Debugger {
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
        let mut d = Debugger::from_runs(ra, rb);
        d.errors = errors;
        if d.errors.is_empty() { d } else { Debugger { a: None, b: None, ..d } }
    }

    pub fn from_runs(a: Option<Run>, b: Option<Run>) -> Debugger {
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
        Debugger {
            a,
            b,
            errors: Vec::new(),
            step: 0,
            selection: None,
            playing: false,
            speed: 4.0,
            next_due: None,
            breakpoints: Breakpoints::default(),
            status,
            divergence,
            scene: scene::SceneState::default(),
            strip: strip::StripState::default(),
            timeline: timeline::TimelineState::default(),
            tree: tree::TreeState::default(),
            inputs: inspector::Inputs::default(),
            frame_seconds: None,
            show_timings: true,
            touch_cache: None,
        }
    }

    /// Replace what is open by the trace(s) at these paths (drag and drop, the Open field).
    pub fn reopen(&mut self, a: &Path, b: Option<&Path>) {
        let keep_speed = self.speed;
        *self = Debugger::open(a, b);
        self.speed = keep_speed;
    }

    pub fn step_count(&self) -> usize {
        self.a.as_ref().map_or(0, |r| r.steps.len())
    }

    pub fn current(&self) -> Option<Step> {
        self.a.as_ref().and_then(|r| r.steps.get(self.step).copied())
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

    pub fn iterations(&self) -> usize {
        self.a.as_ref().map_or(0, |r| r.trace.iterations())
    }

    /// Forward or back by whole iterations, landing on an iteration's search.
    pub fn iteration_by(&mut self, delta: i64) {
        let k = self.iteration_position() + delta;
        if k < 0 {
            self.go_to(if delta < 0 && self.step > 1 { 1 } else { 0 });
        } else if k as usize >= self.iterations() {
            self.go_to(self.step_count() - 1);
        } else {
            self.jump_to_iteration(k as usize);
        }
    }

    pub fn jump_to_iteration(&mut self, k: usize) {
        let k = k.min(self.iterations().saturating_sub(1));
        if self.iterations() > 0 {
            self.go_to(index_of(Step { phase: Phase::Search, iteration: Some(k) }, self.iterations()));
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

    fn touching(&mut self, node: usize) -> &[usize] {
        let fresh = !matches!(&self.touch_cache, Some((n, _)) if *n == node);
        if fresh {
            let steps = self.a.as_ref().map_or_else(Vec::new, |r| r.lineage.touching_steps(&r.trace, node));
            self.touch_cache = Some((node, steps));
        }
        self.touch_cache.as_ref().map_or(&[], |(_, s)| s.as_slice())
    }

    /// Why step i stops playback, if a breakpoint holds there.
    pub fn breakpoint_at(&mut self, i: usize) -> Option<String> {
        let step = self.a.as_ref()?.steps.get(i).copied()?;
        if step.phase == Phase::Collapse && self.breakpoints.collapse {
            return Some("breakpoint: the collapse".into());
        }
        if let (Phase::Search, Some(k)) = (step.phase, step.iteration) {
            if self.breakpoints.iterations.contains(&k) {
                return Some(format!("breakpoint: iteration {k}"));
            }
        }
        let nodes: Vec<usize> = self.breakpoints.nodes.iter().copied().collect();
        for node in nodes {
            if self.touching(node).contains(&i) {
                return Some(format!("breakpoint: node {node} is touched at {step}"));
            }
        }
        None
    }

    /// Run forward to the next step where a breakpoint holds (or to the end).
    pub fn continue_to_breakpoint(&mut self) {
        for i in self.step + 1..self.step_count() {
            if let Some(why) = self.breakpoint_at(i) {
                self.go_to(i);
                self.status = format!("stopped at {}: {why}", self.current().map(|s| s.to_string()).unwrap_or_default());
                self.playing = false;
                return;
            }
        }
        self.go_to(self.step_count().saturating_sub(1));
        self.playing = false;
        self.status = "no breakpoint ahead: stopped at the last step".into();
    }

    pub fn set_playing(&mut self, playing: bool) {
        self.playing = playing && self.step + 1 < self.step_count();
        self.next_due = None;
    }

    /// Advance playback to time `now` (seconds): one step each 1/speed, stopping at breakpoints.
    pub fn tick(&mut self, now: f64) {
        if !self.playing {
            return;
        }
        let period = 1.0 / self.speed.max(0.1) as f64;
        let due = *self.next_due.get_or_insert(now + period);
        if now < due {
            return;
        }
        self.next_due = Some(due.max(now - period) + period);
        self.step_by(1);
        if let Some(why) = self.breakpoint_at(self.step) {
            self.playing = false;
            self.status = format!("stopped at {}: {why}", self.current().map(|s| s.to_string()).unwrap_or_default());
        } else if self.step + 1 >= self.step_count() {
            self.playing = false;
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
        let status = format!("at the first divergence: {d}");
        self.go_to(i);
        if node.is_some() {
            self.selection = node;
            self.strip.follow = true;
        }
        self.playing = false;
        self.status = status;
    }

    pub fn select(&mut self, node: Option<usize>) {
        let m = self.a.as_ref().map_or(0, |r| r.trace.node_count());
        self.selection = node.filter(|&n| n < m);
        self.strip.follow = true;
    }

    fn handle_keys(&mut self, ui: &egui::Ui) {
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        use egui::{Key, Modifiers};
        // Shift+arrow first: consume_key(NONE, ..) would also take a shifted arrow.
        let (shift_right, shift_left, right, left, space, home, end) = ui.input_mut(|i| {
            (
                i.consume_key(Modifiers::SHIFT, Key::ArrowRight) | i.consume_key(Modifiers::NONE, Key::PageDown),
                i.consume_key(Modifiers::SHIFT, Key::ArrowLeft) | i.consume_key(Modifiers::NONE, Key::PageUp),
                i.consume_key(Modifiers::NONE, Key::ArrowRight),
                i.consume_key(Modifiers::NONE, Key::ArrowLeft),
                i.consume_key(Modifiers::NONE, Key::Space),
                i.consume_key(Modifiers::NONE, Key::Home),
                i.consume_key(Modifiers::NONE, Key::End),
            )
        });
        if right {
            self.step_by(1);
        }
        if left {
            self.step_by(-1);
        }
        if shift_right {
            self.iteration_by(1);
        }
        if shift_left {
            self.iteration_by(-1);
        }
        if space {
            self.set_playing(!self.playing);
        }
        if home {
            self.go_to(0);
        }
        if end {
            self.go_to(self.step_count().saturating_sub(1));
        }
    }

    fn dropped_files(&mut self, ui: &egui::Ui) {
        let paths: Vec<PathBuf> = ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()).collect());
        match paths.as_slice() {
            [] => {}
            [a] => self.reopen(a, None),
            [a, b, ..] => self.reopen(a, Some(b)),
        }
    }

    /// The whole window: toolbar, inspector, strip, timeline and the scene (two scenes when diffing).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let started = Instant::now();
        self.dropped_files(ui);
        self.handle_keys(ui);
        self.tick(ui.input(|i| i.time));
        if self.playing {
            ui.ctx().request_repaint();
        }
        let mut reply = Reply::default();

        egui::Panel::top("toolbar").show(ui, |ui| inspector::toolbar(self, ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui, started));
        if self.a.is_none() {
            egui::CentralPanel::default().show(ui, |ui| self.error_page(ui));
            return;
        }
        egui::Panel::left("inspector").default_size(340.0).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| reply.merge(inspector::inspector(self, ui)));
        });
        egui::Panel::bottom("timeline").resizable(true).default_size(150.0).show(ui, |ui| {
            reply.merge(timeline::show(self, ui));
        });
        egui::Panel::bottom("strip").resizable(true).default_size(if self.b.is_some() { 250.0 } else { 150.0 }).show(ui, |ui| {
            reply.merge(self.strips(ui));
        });
        egui::CentralPanel::default().show(ui, |ui| reply.merge(self.central(ui)));

        if let Some(i) = reply.goto {
            self.go_to(i);
        }
        if let Some(node) = reply.select {
            self.select(Some(node));
        }
    }

    fn strips(&mut self, ui: &mut egui::Ui) -> Reply {
        let Some(step) = self.current() else { return Reply::default() };
        let mut reply = Reply::default();
        let sel = self.selection;
        let two = self.b.is_some();
        let h = if two { (ui.available_height() - 8.0) / 2.0 } else { ui.available_height() };
        for (side, run) in [("A", self.a.as_ref()), ("B", self.b.as_ref())] {
            let Some(run) = run else { continue };
            let tag = two.then_some(side);
            ui.allocate_ui(egui::vec2(ui.available_width(), h), |ui| {
                reply.merge(strip::show(ui, run, step, sel, &mut self.strip, tag));
            });
        }
        reply
    }

    fn central(&mut self, ui: &mut egui::Ui) -> Reply {
        let Some(step) = self.current() else { return Reply::default() };
        let mut reply = Reply::default();
        let sel = self.selection;
        let collapse = step.phase == Phase::Collapse;
        let scene_height = if collapse { ui.available_height() * 0.55 } else { ui.available_height() };
        let width = ui.available_width();
        ui.allocate_ui(egui::vec2(width, scene_height), |ui| {
            if let (Some(a), Some(b)) = (&self.a, &self.b) {
                ui.columns(2, |cols| {
                    reply.merge(scene::show(&mut cols[0], a, step, sel, &mut self.scene, Some("A")));
                    reply.merge(scene::show(&mut cols[1], b, step, sel, &mut self.scene, Some("B")));
                });
            } else if let Some(a) = &self.a {
                reply.merge(scene::show(ui, a, step, sel, &mut self.scene, None));
            }
        });
        if collapse {
            if let Some(a) = &self.a {
                reply.merge(tree::show(ui, a, sel, &mut self.tree));
            }
        }
        reply
    }

    fn error_page(&mut self, ui: &mut egui::Ui) {
        ui.add_space(24.0);
        ui.heading(RichText::new("The trace could not be opened").color(Color32::from_rgb(200, 30, 30)));
        ui.add_space(8.0);
        for e in &self.errors {
            ui.label(RichText::new(e).monospace());
        }
        ui.add_space(16.0);
        ui.label("Write a trace with `ploc trace SCENE -o FILE.trace`, then open it here: drop the file on this window or type its path above.");
    }

    fn status_bar(&self, ui: &mut egui::Ui, started: Instant) {
        ui.horizontal(|ui| {
            ui.label(&self.status);
            if !self.show_timings {
                return;
            }
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                let ui_ms = started.elapsed().as_secs_f64() * 1e3;
                let text = match self.frame_seconds {
                    Some(s) => format!("frame {:.1} ms (ui {ui_ms:.1} ms)", s * 1e3),
                    None => format!("ui {ui_ms:.1} ms"),
                };
                ui.label(RichText::new(text).weak());
                if let Some(a) = &self.a {
                    ui.label(RichText::new(format!("opened in {:.2} s", a.load_seconds)).weak());
                }
            });
        });
    }
}
