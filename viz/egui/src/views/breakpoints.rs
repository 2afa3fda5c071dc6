//! The Breakpoints panel: stop when a node is touched, at an iteration, or at the collapse; the
//! breakpoints set so far, each with a button that removes it. What a node breakpoint stops at is
//! session/breakpoints.rs.

use egui::Ui;

use crate::session::{Action, Reply, Session};
use crate::views::fields;

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    ui.horizontal(|ui| {
        let hover = "stops at the mutual merge that creates the node, the search that finds its mutual pair, the merge that consumes it, and the collapse";
        if let Some(text) = fields::submit(ui, "stop when node", "id", 60.0, "Add node breakpoint", Some(hover)) {
            reply.push(Action::AddNodeBreakpoint(text));
        }
    });
    ui.horizontal(|ui| {
        if let Some(text) = fields::submit(ui, "stop at iteration", "k", 60.0, "Add iteration breakpoint", None) {
            reply.push(Action::AddIterationBreakpoint(text));
        }
    });
    let has_collapse = d.a.as_ref().is_some_and(|r| r.trace.collapse.is_some());
    let mut collapse = d.breakpoints.collapse;
    if ui.add_enabled(has_collapse, egui::Checkbox::new(&mut collapse, "stop at the collapse")).changed() {
        reply.push(Action::BreakAtCollapse(collapse));
    }
    ui.horizontal_wrapped(|ui| {
        for &n in &d.breakpoints.nodes {
            if ui.small_button(format!("node {n} ✖")).clicked() {
                reply.push(Action::RemoveNodeBreakpoint(n));
            }
        }
        for &k in &d.breakpoints.iterations {
            if ui.small_button(format!("iteration {k} ✖")).clicked() {
                reply.push(Action::RemoveIterationBreakpoint(k));
            }
        }
    });
    reply
}
