//! The toolbar: the opened runs, the Open field, stepping (by step and by iteration), playback
//! with its speed, Continue to the next breakpoint, Go to a typed step, and the current step's
//! name (one of steps.rs STEP_NAMES) with what it does. Every widget carries a text label, which is
//! also how the UI tests find it.

use egui::{Color32, RichText, Ui};

use crate::session::{Action, Reply, Run, SPEEDS, Session};
use crate::views::{colors, fields};

pub fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

pub fn run_summary(run: &Run) -> String {
    let t = &run.trace;
    let c = &t.config;
    format!(
        "{} · {} primitives · {} iterations · r = {} · ties {} · leaves {}",
        run.label(),
        thousands(t.primitives),
        t.iterations(),
        c.radius,
        c.ties,
        c.leaves
    )
}

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    ui.add_space(2.0);
    ui.horizontal(|ui| {
        ui.label(RichText::new("PLOC debugger").strong());
        for (tag, run) in [("A", d.a.as_ref()), ("B", d.b.as_ref())] {
            if let Some(run) = run {
                ui.separator();
                ui.label(RichText::new(format!("{tag}: {}", run_summary(run))).small());
            }
        }
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            // Right to left: the button first, then the field and its caption.
            ui.with_layout(egui::Layout::left_to_right(egui::Align::Center), |ui| {
                if let Some(text) = fields::submit(ui, "trace", "trace path [trace B]", 220.0, "Open", None) {
                    reply.push(Action::OpenTyped(text));
                }
            });
        });
    });
    if d.a.is_none() {
        return reply;
    }
    ui.horizontal(|ui| {
        let (at_start, at_end) = (d.at_start(), d.at_end());
        let playing = d.playback.playing;
        let buttons = [
            (!at_start, "⏮ First", "Home", Action::First),
            (!at_start, "◀◀ Iteration", "Shift+Left: the previous iteration's nearest-neighbour search", Action::IterationBy(-1)),
            (!at_start, "◀ Step", "Left arrow", Action::StepBy(-1)),
            (!at_end, "Step ▶", "Right arrow", Action::StepBy(1)),
            (!at_end, "Iteration ▶▶", "Shift+Right: the next iteration's nearest-neighbour search", Action::IterationBy(1)),
            (!at_end, "Last ⏭", "End", Action::Last),
        ];
        for (enabled, label, hover, action) in buttons {
            if ui.add_enabled(enabled, egui::Button::new(label)).on_hover_text(hover).clicked() {
                reply.push(action);
            }
        }
        ui.separator();
        let play_label = if playing { "⏸ Pause" } else { "▶ Play" };
        if ui.add_enabled(playing || !at_end, egui::Button::new(play_label)).on_hover_text("Space").clicked() {
            reply.push(Action::SetPlaying(!playing));
        }
        let mut speed = d.playback.speed;
        if ui.add(egui::Slider::new(&mut speed, SPEEDS).logarithmic(true).suffix(" steps/s").text("speed")).changed() {
            reply.push(Action::SetSpeed(speed));
        }
        if ui.add_enabled(!at_end, egui::Button::new("Continue ⏩")).on_hover_text("run to the next breakpoint").clicked() {
            reply.push(Action::Continue);
        }
        ui.separator();
        if let Some(text) = fields::submit(ui, "Go to", "mutual_merges:3 or 3", 130.0, "Go", None) {
            reply.push(Action::JumpTo(text));
        }
    });
    ui.horizontal(|ui| {
        if let Some(step) = d.current() {
            ui.label(RichText::new(step.to_string()).heading().strong().color(colors::accent(ui)));
            ui.label(format!("step {} of {}", d.step + 1, d.step_count()));
            ui.label(RichText::new(step.phase.what()).italics());
        }
        if let Some(p) = &d.problem {
            ui.label(RichText::new(p).color(Color32::from_rgb(200, 40, 40)));
        }
    });
    ui.add_space(2.0);
    reply
}
