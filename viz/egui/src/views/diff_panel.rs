//! The Diff A / B panel: the two runs, their first divergence (diff.rs, in the order of
//! reference/spec/compare.py) with a button that jumps there, and the selected cluster as each
//! run saw it at the current step, differing cells in red.

use egui::{Color32, RichText, Ui};

use crate::session::{Action, Reply, Run, Session};
use crate::views::colors;

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    if let (Some(a), Some(b)) = (&d.a, &d.b) {
        ui.label(format!("A: {}", a.label()));
        ui.label(format!("B: {}", b.label()));
    }
    match &d.divergence {
        None => {
            ui.label(RichText::new("identical: A and B agree on every step, bit for bit").color(colors::NEW_NODE));
        }
        Some(div) => {
            ui.label(RichText::new(div.to_string()).color(Color32::from_rgb(200, 40, 40)));
            if !div.location().is_empty() {
                ui.label(RichText::new(format!("in the file: {}", div.location())).small().weak());
            }
            if ui.button("Jump to first divergence").clicked() {
                reply.push(Action::JumpToDivergence);
            }
        }
    }
    let Some(step) = d.current() else { return reply };
    let (Some(a), Some(b)) = (&d.a, &d.b) else { return reply };
    if b.find(step).is_none() {
        ui.label(RichText::new(format!("B has no step {step}")).italics());
        return reply;
    }
    // The selected cluster as each run saw it at this step.
    let (Some(node), Some(k)) = (d.selection, step.iteration) else { return reply };
    egui::Grid::new("diff-selection").num_columns(3).striped(true).show(ui, |ui| {
        ui.label(RichText::new(format!("node {node}, iteration {k}")).strong());
        ui.label(RichText::new("A").strong());
        ui.label(RichText::new("B").strong());
        ui.end_row();
        let facts = |run: &Run| -> [String; 4] {
            let t = &run.trace;
            match (k < t.iterations()).then(|| run.lineage.holder(t, node, k)).flatten() {
                Some((u, s)) => {
                    let it = t.iteration(k);
                    let nn = it.nn[s] as usize;
                    [format!("{u} (slot {s})"), format!("slot {nn}, node {}", it.clusters[nn]), format!("{:.6e}", it.distance[s]), it.new_node[s].to_string()]
                }
                None => ["-".into(), "-".into(), "-".into(), "-".into()],
            }
        };
        let (fa, fb) = (facts(a), facts(b));
        for (i, what) in ["cluster", "nearest neighbour", "distance", "new node"].iter().enumerate() {
            ui.label(*what);
            let differs = fa[i] != fb[i];
            let color = if differs { Color32::from_rgb(200, 40, 40) } else { ui.visuals().text_color() };
            ui.label(RichText::new(&fa[i]).color(color));
            ui.label(RichText::new(&fb[i]).color(color));
            ui.end_row();
        }
    });
    reply
}
