//! The inspector panel: the current step in numbers, the selected cluster (its children, parent,
//! box, slot and search window, recomputed in the normalised frame) and its history, one line per
//! step that touched it; then the panels of their own files (breakpoints, the diff, the view
//! options) below. Every widget carries a text label, which is also how the UI tests find it.

use egui::{RichText, Ui};

use crate::geometry::{distance, frame_scale};
use crate::lineage::Event;
use crate::session::{Action, Reply, Run, Session};
use crate::steps::{Phase, Step, index_of};
use crate::trace::{STATE_INTERIOR, STATE_LEAF};
use crate::views::toolbar::thousands;
use crate::views::{breakpoints, colors, diff_panel, fields, options};

fn node_link(ui: &mut Ui, node: i32, reply: &mut Reply) {
    if node >= 0 && ui.link(format!("node {node}")).clicked() {
        reply.push(Action::Select(Some(node as usize)));
    }
}

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    let Some(step) = d.current() else { return reply };
    let Some(run) = d.a.as_ref() else { return reply };
    egui::CollapsingHeader::new(RichText::new("This step").strong()).default_open(true).show(ui, |ui| {
        step_numbers(ui, run, step);
    });
    egui::CollapsingHeader::new(RichText::new("Selection").strong()).default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            if let Some(text) = fields::submit(ui, "node", "id", 70.0, "Select", None) {
                reply.push(Action::SelectTyped(text));
            }
            if d.selection.is_some() && ui.button("Clear").clicked() {
                reply.push(Action::Select(None));
            }
        });
        match d.selection {
            Some(node) => selection(ui, run, step, node, &mut reply),
            None => {
                ui.label(RichText::new("Click a cluster in the scene or the strip to select it.").weak());
            }
        }
    });
    if let Some(node) = d.selection {
        egui::CollapsingHeader::new(RichText::new(format!("History of node {node}")).strong()).default_open(true).show(ui, |ui| {
            history(ui, run, node, d.step, &mut reply);
        });
    }
    egui::CollapsingHeader::new(RichText::new("Breakpoints").strong()).default_open(true).show(ui, |ui| reply.merge(breakpoints::show(ui, d)));
    if d.b.is_some() {
        egui::CollapsingHeader::new(RichText::new("Diff A / B").strong()).default_open(true).show(ui, |ui| reply.merge(diff_panel::show(ui, d)));
    }
    egui::CollapsingHeader::new(RichText::new("View").strong()).default_open(true).show(ui, |ui| reply.merge(options::show(ui, d)));
    reply
}

fn step_numbers(ui: &mut Ui, run: &Run, step: Step) {
    let t = &run.trace;
    let grid = |ui: &mut Ui, rows: Vec<(&str, String)>| {
        egui::Grid::new("step-numbers").num_columns(2).striped(true).show(ui, |ui| {
            for (k, v) in rows {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            }
        });
    };
    match (step.phase, step.iteration) {
        (Phase::MortonCodes, _) => grid(
            ui,
            vec![
                ("primitives", thousands(t.primitives)),
                ("Morton code bits", t.config.morton_bits.to_string()),
                ("frame exponent E", t.exponent.to_string()),
                ("centroid bounds lo", format!("{:?}", t.frame_lo)),
                ("centroid bounds hi", format!("{:?}", t.frame_hi)),
            ],
        ),
        (Phase::Sort, _) => grid(
            ui,
            vec![("clusters (sorted primitives)", thousands(t.primitives)), ("leaf node ids", format!("{} .. {}", t.first_leaf(), t.node_count() - 1))],
        ),
        (Phase::NearestNeighbours, Some(k)) => {
            let it = t.iteration(k);
            let mutual = run.mutual[k];
            grid(
                ui,
                vec![
                    ("clusters", thousands(it.len())),
                    ("search radius r", t.config.radius_at(k).to_string()),
                    ("tie rule", t.config.ties.clone()),
                    ("slots in mutual pairs", thousands(mutual)),
                ],
            )
        }
        (Phase::MutualMerges, Some(k)) => {
            let it = t.iteration(k);
            let ids: Vec<i32> = it.new_node.iter().copied().filter(|&n| n >= 0).collect();
            let range = match (ids.iter().min(), ids.iter().max()) {
                (Some(a), Some(b)) => format!("{a} .. {b}"),
                _ => "none".into(),
            };
            grid(ui, vec![("clusters", thousands(it.len())), ("merges (mutual pairs)", thousands(ids.len())), ("new node ids", range)])
        }
        (Phase::Compaction, Some(k)) => {
            let it = t.iteration(k);
            let kept = it.next_position.iter().filter(|&&p| p >= 0).count();
            grid(ui, vec![("slots", thousands(it.len())), ("kept (next array)", thousands(kept)), ("emptied", thousands(it.len() - kept))])
        }
        (Phase::Collapse, _) => {
            if let Some(c) = &t.collapse {
                let leaves = c.state.iter().filter(|&&s| s == STATE_LEAF).count();
                let kept = c.state.iter().filter(|&&s| s != 0).count();
                grid(
                    ui,
                    vec![
                        ("leaf policy", t.config.leaves.clone()),
                        ("binary nodes", thousands(c.state.len())),
                        ("nodes kept", thousands(kept)),
                        ("leaves", thousands(leaves)),
                        ("c_T, c_I", format!("{}, {}", t.config.c_t, t.config.c_i)),
                    ],
                )
            }
        }
        _ => {}
    }
}

fn selection(ui: &mut Ui, run: &Run, step: Step, node: usize, reply: &mut Reply) {
    let t = &run.trace;
    let l = &run.lineage;
    ui.horizontal_wrapped(|ui| {
        ui.label(RichText::new(format!("node {node}")).strong());
        if l.is_leaf(t, node) {
            let pos = node - t.first_leaf();
            ui.label(format!("leaf of primitive {} (Morton position {pos}, code {:#x})", t.order[pos], t.codes[t.order[pos] as usize]));
        } else {
            ui.label("children");
            node_link(ui, t.left[node], reply);
            node_link(ui, t.right[node], reply);
        }
        if l.parent[node] >= 0 {
            ui.label("parent");
            node_link(ui, l.parent[node], reply);
        } else {
            ui.label("(the root)");
        }
    });
    ui.label(RichText::new(format!("box lo {:?}\n    hi {:?}", t.node_lo[node], t.node_hi[node])).monospace().small());
    let a = run.array_of(step);
    let here = l.array(t, a).len();
    match l.slot(t, node, a) {
        Some(s) => {
            ui.label(format!("at this step: slot {s} of {}", thousands(here)));
            if matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges) {
                search_window(ui, run, a, s, reply);
            }
        }
        None if (l.merged[node] as i64) < a as i64 => {
            let holder = l.holder(t, node, a);
            ui.horizontal_wrapped(|ui| {
                ui.label(format!("merged at iteration {}; at this step it is inside", l.merged[node]));
                if let Some((u, s)) = holder {
                    node_link(ui, u as i32, reply);
                    ui.label(format!("(slot {s} of {})", thousands(here)));
                }
            });
            if let (Some((_, s)), true) = (holder, matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges)) {
                search_window(ui, run, a, s, reply);
            }
        }
        None => {
            let parts = l.clusters_of(t, node, a, 10_000);
            ui.label(format!("created at iteration {}; at this step its primitives are in {} clusters", l.created[node], thousands(parts.len())));
        }
    }
    if let Some(c) = &t.collapse {
        let state = match c.state[node] {
            STATE_LEAF => "leaf",
            STATE_INTERIOR => "interior",
            _ => "invalid (below a leaf)",
        };
        egui::Grid::new("collapse-node").num_columns(2).show(ui, |ui| {
            for (k, v) in [
                ("primitives n", c.primitives[node].to_string()),
                ("SA (normalised)", format!("{:.6e}", c.area[node])),
                ("leaf cost (c_I·SA)·n", format!("{:.6e}", c.cost_leaf[node])),
                ("interior cost c_T·SA + C(l) + C(r)", format!("{:.6e}", c.cost_interior[node])),
                ("C(v)", format!("{:.6e}", c.cost[node])),
                ("collapsible", (c.collapsible[node] != 0).to_string()),
                ("state", state.to_string()),
                ("id in the final BVH", c.new_id[node].to_string()),
            ] {
                ui.label(k);
                ui.label(v);
                ui.end_row();
            }
        });
    }
}

/// The 2r candidates around slot s with their distances, recomputed from the node boxes in the
/// normalised frame (display only; the chosen one must equal the recorded distance).
fn search_window(ui: &mut Ui, run: &Run, k: usize, s: usize, reply: &mut Reply) {
    let t = &run.trace;
    if k >= t.iterations() {
        return;
    }
    let it = t.iteration(k);
    let r = t.config.radius_at(k);
    let sc = frame_scale(t.exponent);
    let me = it.clusters[s] as usize;
    let nn = it.nn[s] as usize;
    ui.label(format!("search window: slots {} .. {} (r = {r})", s.saturating_sub(r), (s + r).min(it.len() - 1)));
    egui::Grid::new("window").num_columns(4).striped(true).show(ui, |ui| {
        ui.label(RichText::new("slot").strong());
        ui.label(RichText::new("node").strong());
        ui.label(RichText::new("d = SA(union)").strong());
        ui.label("");
        ui.end_row();
        for j in s.saturating_sub(r)..(s + r + 1).min(it.len()) {
            if j == s {
                continue;
            }
            let v = it.clusters[j] as usize;
            let d = distance(t.node_lo[me], t.node_hi[me], t.node_lo[v], t.node_hi[v], sc);
            let chosen = j == nn;
            let color = if chosen { colors::CHOSEN } else { ui.visuals().text_color() };
            ui.label(RichText::new(j.to_string()).color(color));
            node_link(ui, v as i32, reply);
            ui.label(RichText::new(format!("{d:.6e}")).monospace().color(color));
            let mut note = String::new();
            if chosen {
                note.push_str("chosen");
                if d.to_bits() != it.distance[s].to_bits() {
                    note.push_str(&format!(" — trace says {:.6e}!", it.distance[s]));
                }
            }
            if it.nn[j] as usize == s {
                note.push_str(if chosen { ", mutual" } else { "picks this one" });
            }
            ui.label(RichText::new(note).color(color));
            ui.end_row();
        }
    });
}

fn history(ui: &mut Ui, run: &Run, node: usize, current: usize, reply: &mut Reply) {
    let t = &run.trace;
    let k = t.iterations();
    let at = |phase, it: usize| index_of(Step { phase, iteration: Some(it) }, k);
    for event in run.lineage.history(t, node) {
        let (step, text) = match event {
            Event::Leaf { primitive, position, code } => (1, format!("sort: leaf of primitive {primitive}, Morton position {position} (code {code:#x})")),
            Event::Created { iteration, slot, left, right } => {
                (at(Phase::MutualMerges, iteration), format!("iteration {iteration} · mutual_merges: created at slot {slot} from nodes {left} and {right}"))
            }
            Event::Searched { iteration, slot, nn_slot, nn_node, distance, mutual } => (
                at(Phase::NearestNeighbours, iteration),
                format!(
                    "iteration {iteration} · nearest_neighbours: slot {slot} chose node {nn_node} (slot {nn_slot}), d = {distance:.4e}{}",
                    if mutual { ", mutual" } else { "" }
                ),
            ),
            Event::Merged { iteration, partner, parent, .. } => {
                (at(Phase::MutualMerges, iteration), format!("iteration {iteration} · mutual_merges: merged with node {partner} into node {parent}"))
            }
            Event::Moved { iteration, from, to } => (at(Phase::Compaction, iteration), format!("iteration {iteration} · compaction: slot {from} -> {to}")),
            Event::Collapse { state, collapsible, cost, new_id } => {
                let what = match state {
                    STATE_LEAF => format!("becomes BVH leaf {new_id}"),
                    STATE_INTERIOR => format!("stays interior (BVH node {new_id})"),
                    _ => "removed (below a leaf)".into(),
                };
                (index_of(Step { phase: Phase::Collapse, iteration: None }, k), format!("collapse: {what}; C = {cost:.4e}, collapsible {collapsible}"))
            }
        };
        if ui.selectable_label(step == current, text).clicked() {
            reply.push(Action::GoTo(step));
        }
    }
}

