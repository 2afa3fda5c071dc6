//! The toolbar (stepping, playback, go-to) and the inspector panel: the current step in numbers,
//! the selected cluster with its search window and history, breakpoints, the diff and the view
//! options. Every widget here carries a text label, which is also how the UI tests find it.

use egui::{Color32, RichText, Ui};

use crate::app::{Debugger, Reply, Run};
use crate::geometry::{distance, frame_scale};
use crate::lineage::Event;
use crate::steps::{self, Phase, Step, index_of};
use crate::trace::{STATE_INTERIOR, STATE_LEAF};
use crate::views::{colors, scene};

/// Text being typed into the panel's fields.
#[derive(Clone, Debug, Default)]
pub struct Inputs {
    pub goto: String,
    pub select: String,
    pub node_breakpoint: String,
    pub iteration_breakpoint: String,
    pub open: String,
    /// The last input error, shown under the toolbar.
    pub problem: Option<String>,
}

fn thousands(n: usize) -> String {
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

pub fn toolbar(d: &mut Debugger, ui: &mut Ui) {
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
            let open = ui.button("Open");
            let field = ui.add(egui::TextEdit::singleline(&mut d.inputs.open).hint_text("trace path [trace B]").desired_width(220.0));
            if open.clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
                let parts: Vec<String> = d.inputs.open.split_whitespace().map(String::from).collect();
                if let Some(a) = parts.first() {
                    let b = parts.get(1).map(std::path::PathBuf::from);
                    let open = std::mem::take(&mut d.inputs.open);
                    d.reopen(std::path::Path::new(a), b.as_deref());
                    d.inputs.open = open;
                }
            }
        });
    });
    if d.a.is_none() {
        return;
    }
    ui.horizontal(|ui| {
        let last = d.step_count().saturating_sub(1);
        let at_start = d.step == 0;
        let at_end = d.step >= last;
        if ui.add_enabled(!at_start, egui::Button::new("⏮ First")).on_hover_text("Home").clicked() {
            d.go_to(0);
        }
        if ui.add_enabled(!at_start, egui::Button::new("◀◀ Iteration")).on_hover_text("Shift+Left: the previous iteration's search").clicked() {
            d.iteration_by(-1);
        }
        if ui.add_enabled(!at_start, egui::Button::new("◀ Step")).on_hover_text("Left arrow").clicked() {
            d.step_by(-1);
        }
        if ui.add_enabled(!at_end, egui::Button::new("Step ▶")).on_hover_text("Right arrow").clicked() {
            d.step_by(1);
        }
        if ui.add_enabled(!at_end, egui::Button::new("Iteration ▶▶")).on_hover_text("Shift+Right: the next iteration's search").clicked() {
            d.iteration_by(1);
        }
        if ui.add_enabled(!at_end, egui::Button::new("Last ⏭")).on_hover_text("End").clicked() {
            d.go_to(last);
        }
        ui.separator();
        let play_label = if d.playing { "⏸ Pause" } else { "▶ Play" };
        if ui.add_enabled(d.playing || !at_end, egui::Button::new(play_label)).on_hover_text("Space").clicked() {
            d.set_playing(!d.playing);
        }
        ui.add(egui::Slider::new(&mut d.speed, 0.5..=60.0).logarithmic(true).suffix(" steps/s").text("speed"));
        if ui.add_enabled(!at_end, egui::Button::new("Continue ⏩")).on_hover_text("run to the next breakpoint").clicked() {
            d.continue_to_breakpoint();
        }
        ui.separator();
        ui.label("Go to");
        let field = ui.add(egui::TextEdit::singleline(&mut d.inputs.goto).hint_text("merge:3 or 3").desired_width(90.0));
        let go = ui.button("Go");
        if go.clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
            let result = steps::parse(&d.inputs.goto).and_then(|s| d.jump_to_step(s));
            d.inputs.problem = result.err();
        }
    });
    ui.horizontal(|ui| {
        if let Some(step) = d.current() {
            ui.label(RichText::new(step.to_string()).heading().strong().color(colors::accent(ui)));
            ui.label(format!("step {} of {}", d.step + 1, d.step_count()));
            ui.label(RichText::new(step.phase.what()).italics());
        }
        if let Some(p) = &d.inputs.problem {
            ui.label(RichText::new(p).color(Color32::from_rgb(200, 40, 40)));
        }
    });
    ui.add_space(2.0);
}

fn node_link(ui: &mut Ui, node: i32, reply: &mut Reply) {
    if node >= 0 && ui.link(format!("node {node}")).clicked() {
        reply.select = Some(node as usize);
    }
}

pub fn inspector(d: &mut Debugger, ui: &mut Ui) -> Reply {
    let mut reply = Reply::default();
    let Some(step) = d.current() else { return reply };
    let Some(run) = d.a.as_ref() else { return reply };
    egui::CollapsingHeader::new(RichText::new("This step").strong()).default_open(true).show(ui, |ui| {
        step_numbers(ui, run, step);
    });
    egui::CollapsingHeader::new(RichText::new("Selection").strong()).default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.label("node");
            let field = ui.add(egui::TextEdit::singleline(&mut d.inputs.select).hint_text("id").desired_width(70.0));
            let go = ui.button("Select");
            if go.clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
                match d.inputs.select.trim().parse::<usize>() {
                    Ok(n) if n < run.trace.node_count() => reply.select = Some(n),
                    _ => d.inputs.problem = Some(format!("no node {:?}: ids are 0 .. {}", d.inputs.select.trim(), run.trace.node_count() - 1)),
                }
            }
            if d.selection.is_some() && ui.button("Clear").clicked() {
                d.selection = None;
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
    egui::CollapsingHeader::new(RichText::new("Breakpoints").strong()).default_open(true).show(ui, |ui| breakpoints(d, ui));
    if d.b.is_some() {
        egui::CollapsingHeader::new(RichText::new("Diff A / B").strong()).default_open(true).show(ui, |ui| diff_panel(d, ui));
    }
    egui::CollapsingHeader::new(RichText::new("View").strong()).default_open(true).show(ui, |ui| view_options(d, ui));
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
        (Phase::Morton, _) => grid(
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
        (Phase::Search, Some(k)) => {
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
        (Phase::Merge, Some(k)) => {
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
            if matches!(step.phase, Phase::Search | Phase::Merge) {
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
            if let (Some((_, s)), true) = (holder, matches!(step.phase, Phase::Search | Phase::Merge)) {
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
                (at(Phase::Merge, iteration), format!("iteration {iteration} · merge: created at slot {slot} from nodes {left} and {right}"))
            }
            Event::Searched { iteration, slot, nn_slot, nn_node, distance, mutual } => (
                at(Phase::Search, iteration),
                format!(
                    "iteration {iteration} · search: slot {slot} chose node {nn_node} (slot {nn_slot}), d = {distance:.4e}{}",
                    if mutual { ", mutual" } else { "" }
                ),
            ),
            Event::Merged { iteration, partner, parent, .. } => {
                (at(Phase::Merge, iteration), format!("iteration {iteration} · merge: merged with node {partner} into node {parent}"))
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
            reply.goto = Some(step);
        }
    }
}

fn breakpoints(d: &mut Debugger, ui: &mut Ui) {
    ui.horizontal(|ui| {
        ui.label("stop when node");
        let field = ui.add(egui::TextEdit::singleline(&mut d.inputs.node_breakpoint).hint_text("id").desired_width(60.0));
        let add = ui.button("Add node breakpoint").on_hover_text(
            "stops at the merge that creates the node, the search that finds its mutual pair, the merge that consumes it, and the collapse",
        );
        if add.clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
            let m = d.a.as_ref().map_or(0, |r| r.trace.node_count());
            match d.inputs.node_breakpoint.trim().parse::<usize>() {
                Ok(n) if n < m => {
                    d.breakpoints.nodes.insert(n);
                    d.inputs.problem = None;
                }
                _ => d.inputs.problem = Some(format!("no node {:?} to break on", d.inputs.node_breakpoint.trim())),
            }
        }
    });
    ui.horizontal(|ui| {
        ui.label("stop at iteration");
        let field = ui.add(egui::TextEdit::singleline(&mut d.inputs.iteration_breakpoint).hint_text("k").desired_width(60.0));
        let add = ui.button("Add iteration breakpoint");
        if add.clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
            match d.inputs.iteration_breakpoint.trim().parse::<usize>() {
                Ok(k) if k < d.iterations() => {
                    d.breakpoints.iterations.insert(k);
                    d.inputs.problem = None;
                }
                _ => d.inputs.problem = Some(format!("no iteration {:?}: the trace has 0 .. {}", d.inputs.iteration_breakpoint.trim(), d.iterations().saturating_sub(1))),
            }
        }
    });
    let has_collapse = d.a.as_ref().is_some_and(|r| r.trace.collapse.is_some());
    ui.add_enabled(has_collapse, egui::Checkbox::new(&mut d.breakpoints.collapse, "stop at the collapse"));
    let mut remove_node = None;
    let mut remove_iteration = None;
    ui.horizontal_wrapped(|ui| {
        for &n in &d.breakpoints.nodes {
            if ui.small_button(format!("node {n} ✖")).clicked() {
                remove_node = Some(n);
            }
        }
        for &k in &d.breakpoints.iterations {
            if ui.small_button(format!("iteration {k} ✖")).clicked() {
                remove_iteration = Some(k);
            }
        }
    });
    if let Some(n) = remove_node {
        d.breakpoints.nodes.remove(&n);
    }
    if let Some(k) = remove_iteration {
        d.breakpoints.iterations.remove(&k);
    }
}

fn diff_panel(d: &mut Debugger, ui: &mut Ui) {
    let mut jump = false;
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
            jump = ui.button("Jump to first divergence").clicked();
        }
    }
    if jump {
        d.jump_to_divergence();
    }
    let Some(step) = d.current() else { return };
    let (Some(a), Some(b)) = (&d.a, &d.b) else { return };
    if b.find(step).is_none() {
        ui.label(RichText::new(format!("B has no step {step}")).italics());
        return;
    }
    // The selected cluster as each run saw it at this step.
    let (Some(node), Some(k)) = (d.selection, step.iteration) else { return };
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
}

fn view_options(d: &mut Debugger, ui: &mut Ui) {
    let s = &mut d.scene;
    ui.horizontal(|ui| {
        ui.label("projection");
        for (i, (_, _, name)) in scene::AXES.iter().enumerate() {
            if ui.selectable_label(s.axes == Some(i), *name).clicked() {
                s.axes = Some(i);
                s.reset = true;
            }
        }
        if ui.button("Fit").clicked() {
            s.reset = true;
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut s.arrows, "nearest-neighbour arrows");
        ui.checkbox(&mut s.backdrop, "primitives");
        ui.checkbox(&mut s.window, "search window");
    });
    ui.horizontal(|ui| {
        let mut dark = ui.visuals().dark_mode;
        if ui.checkbox(&mut dark, "dark theme").changed() {
            ui.ctx().set_visuals(if dark { egui::Visuals::dark() } else { egui::Visuals::light() });
        }
    });
    colors::legend(ui);
}
