//! The cluster array in Morton order, as a strip of slots: arcs to each slot's nearest neighbour
//! (mutual pairs in orange), the search window of radius r around the selected cluster with each
//! candidate's distance as a bar (recomputed in the normalised frame, display only), the merges
//! (new node ids at the lower slot, the upper slot emptied) and, at compaction, the next array
//! below with a line from every kept slot to its new place.
//!
//! Zoomed out below a pixel per slot, slots are aggregated per pixel column (the share of slots
//! in mutual pairs sets the colour), so a 200k-slot array stays one pass over what is visible.

use egui::{Align2, Color32, FontId, Rect, Sense, Ui, pos2, vec2};

use crate::geometry::{distance, frame_scale};
use crate::session::{Action, Reply, Run, Session};
use crate::steps::{Phase, Step};
use crate::views::memory::{self, Side};
use crate::views::colors::{self, with_alpha};
use crate::views::paint::{MeshBuilder, ramp};

/// The zoom and scroll of one strip (A or B), kept in egui memory between frames.
#[derive(Clone)]
struct StripState {
    /// Pixels per slot.
    cell: f32,
    /// The slot at the left edge.
    first: f32,
    /// Keep the selected cluster in view; off once the user scrolls, on again for a selection
    /// made elsewhere.
    follow: bool,
    /// The (selection, step) the view last scrolled for, and the node this strip's own click picked.
    followed: Option<(Option<usize>, Step)>,
    picked: Option<usize>,
    /// The last frame's layout: the x of slot 0's left edge and the y of the cells' middle.
    last_layout: Option<(f32, f32)>,
}

impl Default for StripState {
    fn default() -> Self {
        StripState { cell: 18.0, first: 0.0, follow: true, followed: None, picked: None, last_layout: None }
    }
}

fn state_id(side: Side) -> egui::Id {
    egui::Id::unique(("ploc-strip", side))
}

/// Where slot j of the top row of `side`'s strip was drawn in the last frame drawn with `ctx`.
pub fn slot_center(ctx: &egui::Context, side: Side, j: usize) -> Option<egui::Pos2> {
    let s = memory::peek::<StripState>(ctx, state_id(side))?;
    s.last_layout.map(|(x0, y)| pos2(x0 + (j as f32 + 0.5) * s.cell, y))
}

const ROW: f32 = 22.0;

/// The cluster array of run `side` at the session's step.
pub fn show(ui: &mut Ui, s: &Session, side: Side) -> Reply {
    let (Some(run), Some(step)) = (side.run(s), s.current()) else { return Reply::default() };
    let mut state: StripState = memory::take(ui, state_id(side));
    let reply = draw(ui, run, step, s.selection, &mut state, side.tag(s));
    memory::put(ui, state_id(side), state);
    reply
}

fn draw(ui: &mut Ui, run: &Run, step: Step, selection: Option<usize>, state: &mut StripState, tag: Option<&str>) -> Reply {
    let mut reply = Reply::default();
    let t = &run.trace;
    let l = &run.lineage;
    let a = run.array_of(step);
    // Search and merge look at iteration k's array; compaction shows k's array above k+1's.
    let top = if step.phase == Phase::Compaction { a - 1 } else { a };
    let array = l.array(t, top);
    let it = (top < t.iterations()).then(|| t.iteration(top));
    let slots = array.len();
    let size = vec2(ui.available_width(), ui.available_height().max(90.0));
    let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
    let rect = response.rect;
    let painter = painter.with_clip_rect(rect);
    let dark = ui.visuals().dark_mode;
    painter.rect_filled(rect, 0.0, if dark { Color32::from_gray(28) } else { Color32::from_gray(250) });

    let sel_slot = selection.and_then(|s| l.holder(t, s, top)).map(|(_, slot)| slot);
    let width = rect.width() - 16.0;
    if state.followed != Some((selection, step)) {
        // A selection made elsewhere (not by this strip's click) brings the strip back to it.
        if selection.is_some() && selection != state.picked {
            state.follow = true;
        }
        if let (true, Some(s)) = (state.follow, sel_slot) {
            state.first = s as f32 - width / state.cell * 0.5;
        }
        state.followed = Some((selection, step));
        state.picked = None;
    }
    if response.dragged() {
        state.first -= response.drag_delta().x / state.cell;
        state.follow = false;
    }
    if response.hovered() {
        let (scroll, scroll_x) = ui.input(|i| (i.smooth_scroll_delta.y, i.smooth_scroll_delta.x));
        if scroll != 0.0 {
            let p = response.hover_pos().map_or(rect.center().x, |p| p.x);
            let at = state.first + (p - rect.left() - 8.0) / state.cell;
            state.cell = (state.cell * (scroll * 0.003).exp()).clamp(width / slots.max(1) as f32 * 0.999, 64.0);
            state.first = at - (p - rect.left() - 8.0) / state.cell;
        }
        state.first -= scroll_x / state.cell;
    }
    let visible_slots = width / state.cell;
    state.first = state.first.clamp(0.0, (slots as f32 - visible_slots).max(0.0));
    let cell = state.cell;
    let first = state.first;
    let x_of = move |j: f32| rect.left() + 8.0 + (j - first) * cell;
    let arcs_h = 34.0;
    let y_cells = rect.top() + 18.0 + arcs_h;
    let bars_h = 30.0;
    let y_next = y_cells + ROW + bars_h + 26.0;
    state.last_layout = Some((rect.left() + 8.0 - first * cell, y_cells + ROW * 0.5));
    let text = ui.visuals().text_color();
    let weak = ui.visuals().weak_text_color();

    let mut mesh = MeshBuilder::default();
    let j0 = state.first.floor().max(0.0) as usize;
    let j1 = ((state.first + visible_slots).ceil() as usize + 1).min(slots);
    let is_mutual = |j: usize| it.is_some_and(|it| it.is_mutual(j));
    let slot_color = |j: usize| -> Color32 {
        match (step.phase, it) {
            (Phase::MortonCodes | Phase::Sort, _) => ramp(j as f32 / slots.max(2) as f32),
            (Phase::MutualMerges, Some(it)) if it.new_node[j] >= 0 => colors::NEW_NODE,
            (Phase::MutualMerges | Phase::Compaction, Some(it)) if it.next_position[j] < 0 => colors::EMPTIED,
            (Phase::NearestNeighbours, Some(_)) if is_mutual(j) => colors::MUTUAL,
            _ => with_alpha(colors::CLUSTER, 170),
        }
    };

    // The search window behind the cells.
    if let (Some(s), Some(_)) = (sel_slot, it.filter(|_| matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges))) {
        let r = t.config.radius_at(top) as f32;
        let band = Rect::from_min_max(pos2(x_of(s as f32 - r), y_cells - 4.0), pos2(x_of(s as f32 + r + 1.0), y_cells + ROW + bars_h));
        mesh.rect_filled(band, with_alpha(colors::WINDOW, 40));
    }

    if cell >= 2.0 {
        for j in j0..j1 {
            let x = x_of(j as f32);
            let r = Rect::from_min_size(pos2(x, y_cells), vec2((cell - 1.0).max(1.0), ROW));
            mesh.rect_filled(r, slot_color(j));
            if Some(j) == sel_slot {
                mesh.rect_outline(r.expand(2.0), 2.0, colors::SELECTED);
            }
        }
    } else {
        // Aggregate: one column per pixel, coloured by the share of slots in mutual pairs.
        let cols = width.max(1.0) as usize;
        for c in 0..cols {
            let a0 = (state.first + c as f32 / cell) as usize;
            let a1 = ((state.first + (c + 1) as f32 / cell) as usize).min(slots);
            if a0 >= a1 {
                continue;
            }
            let m = (a0..a1).filter(|&j| is_mutual(j)).count() as f32 / (a1 - a0) as f32;
            let base = if it.is_some() { colors::CLUSTER } else { ramp(a0 as f32 / slots.max(2) as f32) };
            let c32 = if m > 0.0 && step.phase != Phase::Compaction { lerp(base, colors::MUTUAL, m) } else { base };
            mesh.rect_filled(Rect::from_min_size(pos2(rect.left() + 8.0 + c as f32, y_cells), vec2(1.0, ROW)), c32);
        }
        if let Some(s) = sel_slot {
            let x = x_of(s as f32);
            mesh.rect_filled(Rect::from_min_size(pos2(x - 1.0, y_cells - 3.0), vec2(3.0, ROW + 6.0)), colors::SELECTED);
        }
    }

    // Arcs to nearest neighbours (search and merge).
    if let Some(it) = it.filter(|_| matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges) && cell >= 3.0) {
        for j in j0..j1 {
            let nn = it.nn[j] as usize;
            let mutual = it.nn[nn] as usize == j;
            if mutual && j > nn && nn >= j0 {
                continue;
            }
            let (xa, xb) = (x_of(j as f32 + 0.5), x_of(nn as f32 + 0.5));
            let h = ((xb - xa).abs() * 0.5).min(arcs_h - 2.0).max(4.0);
            let color = if mutual { colors::MUTUAL } else { with_alpha(colors::ARROW, 170) };
            let w = if mutual { 1.8 } else { 1.0 };
            let mut prev = pos2(xa, y_cells - 1.0);
            for s in 1..=8 {
                let f = s as f32 / 8.0;
                let p = pos2(xa + (xb - xa) * f, y_cells - 1.0 - h * 4.0 * f * (1.0 - f));
                mesh.line(prev, p, w, color);
                prev = p;
            }
            if !mutual {
                mesh.triangle(prev, prev + vec2(-3.0, -5.0), prev + vec2(3.0, -5.0), color);
            }
        }
    }

    // Candidate distances in the window, as bars under the cells.
    if let (Some(s), Some(it)) = (sel_slot, it.filter(|_| matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges))) {
        let r = t.config.radius_at(top);
        let sc = frame_scale(t.exponent);
        let me = it.clusters[s] as usize;
        let cand: Vec<(usize, f32)> = (s.saturating_sub(r)..(s + r + 1).min(slots))
            .filter(|&j| j != s)
            .map(|j| {
                let v = it.clusters[j] as usize;
                (j, distance(t.node_lo[me], t.node_hi[me], t.node_lo[v], t.node_hi[v], sc))
            })
            .collect();
        let max = cand.iter().map(|c| c.1).fold(0.0f32, f32::max).max(f32::MIN_POSITIVE);
        let chosen = it.nn[s] as usize;
        for &(j, d) in &cand {
            let h = (d / max * bars_h).max(1.0);
            let x = x_of(j as f32);
            let color = if j == chosen { colors::CHOSEN } else { colors::WINDOW };
            mesh.rect_filled(Rect::from_min_max(pos2(x + cell * 0.15, y_cells + ROW + 2.0), pos2(x + cell * 0.85, y_cells + ROW + 2.0 + h)), color);
        }
        let y = y_cells + ROW + bars_h + 4.0;
        if cell >= 44.0 {
            for &(j, d) in &cand {
                let color = if j == chosen { colors::CHOSEN } else { text };
                painter.text(pos2(x_of(j as f32 + 0.5), y), Align2::CENTER_TOP, format!("{d:.3e}"), FontId::monospace(9.0), color);
            }
        } else {
            let d = it.distance[s];
            painter.text(pos2(x_of(chosen as f32 + 0.5), y), Align2::CENTER_TOP, format!("nn d = {d:.4e}"), FontId::monospace(10.0), colors::CHOSEN);
        }
    }

    // Compaction: the next array, with a line from each kept slot to its new place.
    if let (Phase::Compaction, Some(it)) = (step.phase, it) {
        let next = l.array(t, a);
        for (j, &p) in it.next_position.iter().enumerate().take(j1).skip(j0) {
            let xa = x_of(j as f32 + 0.5);
            if p < 0 {
                continue;
            }
            let xb = x_of(p as f32 + 0.5);
            let color = if it.new_node[j] >= 0 { colors::NEW_NODE } else { with_alpha(colors::ARROW, 160) };
            mesh.line(pos2(xa, y_cells + ROW), pos2(xb, y_next), 1.0, color);
        }
        if cell >= 2.0 {
            let p0 = state.first.floor().max(0.0) as usize;
            for p in p0..(p0 + visible_slots as usize + 2).min(next.len()) {
                let fresh = run.lineage.created[next[p] as usize] == top as i32;
                let color = if fresh { colors::NEW_NODE } else { with_alpha(colors::CLUSTER, 170) };
                let r = Rect::from_min_size(pos2(x_of(p as f32), y_next), vec2((cell - 1.0).max(1.0), ROW));
                mesh.rect_filled(r, color);
                if selection.and_then(|s| l.slot(t, s, a)) == Some(p) {
                    mesh.rect_outline(r.expand(2.0), 2.0, colors::SELECTED);
                }
            }
        }
    }
    painter.add(mesh.into_shape());

    // Node ids inside wide cells.
    if cell >= 30.0 {
        for j in j0..j1 {
            let label = match (step.phase, it) {
                (Phase::MutualMerges, Some(it)) if it.new_node[j] >= 0 => format!("+{}", it.new_node[j]),
                _ => array[j].to_string(),
            };
            painter.text(pos2(x_of(j as f32 + 0.5), y_cells + ROW * 0.5), Align2::CENTER_CENTER, label, FontId::monospace(9.0), Color32::WHITE);
        }
    }

    let head = format!(
        "{}cluster array{} · {} slots · showing {} .. {}{}",
        tag.map_or(String::new(), |t| format!("{t} · ")),
        if top < t.iterations() { format!(" of iteration {top}") } else { String::new() },
        slots,
        j0,
        j1.saturating_sub(1),
        if step.phase == Phase::Compaction { format!(" · below: the next array ({} clusters)", l.array(t, a).len()) } else { String::new() }
    );
    painter.text(rect.left_top() + vec2(8.0, 3.0), Align2::LEFT_TOP, head, FontId::proportional(12.0), text);
    if tag.is_none() {
        painter.text(rect.right_bottom() + vec2(-8.0, -10.0), Align2::RIGHT_BOTTOM, "drag to scroll · wheel to zoom · click a slot to select", FontId::proportional(10.0), weak);
    }

    // Overview: where the visible part lies in the whole array.
    let ov = Rect::from_min_size(pos2(rect.left() + 8.0, rect.bottom() - 6.0), vec2(width, 3.0));
    painter.rect_filled(ov, 0.0, with_alpha(colors::ARROW, 60));
    if slots > 0 {
        let f0 = state.first / slots as f32;
        let f1 = ((state.first + visible_slots) / slots as f32).min(1.0);
        painter.rect_filled(Rect::from_min_max(pos2(ov.left() + f0 * width, ov.top()), pos2(ov.left() + f1 * width, ov.bottom())), 0.0, colors::CLUSTER);
    }

    if let Some(p) = response.interact_pointer_pos().filter(|_| response.clicked()).or(response.hover_pos()) {
        let in_top = (y_cells - arcs_h..y_cells + ROW + bars_h).contains(&p.y);
        let in_next = step.phase == Phase::Compaction && (y_next..y_next + ROW).contains(&p.y);
        let j = (state.first + (p.x - rect.left() - 8.0) / cell).floor();
        let list = if in_next { l.array(t, a) } else { array };
        if (in_top || in_next) && j >= 0.0 && (j as usize) < list.len() {
            let j = j as usize;
            let node = list[j] as usize;
            if response.clicked() {
                reply.push(Action::Select(Some(node)));
                state.follow = false;
                state.picked = Some(node);
            }
            let mut tip = format!("slot {j}: node {node}");
            if let Some(it) = it.filter(|_| !in_next) {
                let nn = it.nn[j] as usize;
                tip.push_str(&format!("\nnearest neighbour: slot {nn} (node {}), d = {:.4e}", it.clusters[nn], it.distance[j]));
                if it.new_node[j] >= 0 {
                    tip.push_str(&format!("\nmutual_merges: creates node {}", it.new_node[j]));
                }
                if it.next_position[j] >= 0 {
                    tip.push_str(&format!("\ncompaction: -> slot {} of the next array", it.next_position[j]));
                } else {
                    tip.push_str("\ncompaction: emptied");
                }
            }
            response.on_hover_text_at_pointer(tip);
        }
    }
    reply
}

fn lerp(a: Color32, b: Color32, f: f32) -> Color32 {
    let m = |x: u8, y: u8| (x as f32 + (y as f32 - x as f32) * f) as u8;
    Color32::from_rgb(m(a.r(), b.r()), m(a.g(), b.g()), m(a.b(), b.b()))
}
