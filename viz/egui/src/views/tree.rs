//! The collapse on the tree: an icicle of the binary tree under a focus node, one row per depth,
//! each node as wide as its primitive count, coloured by the collapse's decision (BVH leaf,
//! interior, or invalid below a leaf), with the costs on hover. Nodes narrower than a pixel are not
//! drawn one by one: their parent's bar already covers them.

use egui::{Align2, Color32, FontId, Rect, Sense, Ui, pos2, vec2};

use crate::session::{Action, Reply, Session, ViewOptions};
use crate::trace::{STATE_INTERIOR, STATE_LEAF};
use crate::views::colors::{self, with_alpha};
use crate::views::paint::MeshBuilder;

const ROW: f32 = 16.0;

/// The collapse of run A under the session's tree focus.
pub fn show(ui: &mut Ui, s: &Session) -> Reply {
    let mut reply = Reply::default();
    let Some(run) = s.a.as_ref() else { return reply };
    let selection = s.selection;
    let t = &run.trace;
    let Some(c) = &t.collapse else { return reply };
    let focus = if s.view.tree_focus < t.node_count() { s.view.tree_focus } else { 0 };
    let refocus = |u: usize| Action::SetView(ViewOptions { tree_focus: u, ..s.view.clone() });
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new(format!("collapse decisions under node {focus}")).strong());
        if ui.button("Root").clicked() {
            reply.push(refocus(0));
        }
        if ui.add_enabled(run.lineage.parent[focus] >= 0, egui::Button::new("Up")).clicked() {
            reply.push(refocus(run.lineage.parent[focus] as usize));
        }
        if let Some(sel) = selection {
            if ui.button("Focus on selection").clicked() {
                reply.push(refocus(sel));
            }
        }
        for (col, what) in [(colors::LEAF, "BVH leaf"), (colors::INTERIOR, "interior"), (colors::INVALID, "invalid (below a leaf)")] {
            ui.label(egui::RichText::new("■").color(col));
            ui.label(egui::RichText::new(what).small());
        }
    });
    let size = ui.available_size().max(vec2(64.0, 48.0));
    let (response, painter) = ui.allocate_painter(size, Sense::click());
    let rect = response.rect;
    let painter = painter.with_clip_rect(rect);
    let rows = ((rect.height() - 4.0) / ROW).floor().max(1.0) as usize;
    let mut mesh = MeshBuilder::default();
    let mut boxes: Vec<(Rect, usize)> = Vec::new();
    let mut stack = vec![(focus, rect.left() + 4.0, rect.right() - 4.0, 0usize)];
    while let Some((u, x0, x1, depth)) = stack.pop() {
        if depth >= rows || x1 - x0 < 0.5 || boxes.len() > 200_000 {
            continue;
        }
        let r = Rect::from_min_max(pos2(x0, rect.top() + 2.0 + depth as f32 * ROW), pos2(x1, rect.top() + depth as f32 * ROW + ROW));
        let fill = match c.state[u] {
            STATE_LEAF => colors::LEAF,
            STATE_INTERIOR => colors::INTERIOR,
            _ => colors::INVALID,
        };
        mesh.rect_filled(r, fill);
        if c.collapsible[u] != 0 && r.width() >= 3.0 {
            mesh.rect_filled(Rect::from_min_max(r.left_top(), pos2(r.right(), r.top() + 3.0)), with_alpha(Color32::from_rgb(250, 210, 40), 230));
        }
        if Some(u) == selection {
            mesh.rect_outline(r.expand(1.5), 2.0, colors::SELECTED);
        }
        boxes.push((r, u));
        let (l, rr) = (t.left[u], t.right[u]);
        if l < 0 || rr < 0 || l as usize <= u || rr as usize <= u {
            continue;
        }
        let (nl, nr) = (c.primitives[l as usize].max(1) as f32, c.primitives[rr as usize].max(1) as f32);
        let split = x0 + (x1 - x0) * nl / (nl + nr);
        stack.push((rr as usize, split, x1, depth + 1));
        stack.push((l as usize, x0, split, depth + 1));
    }
    painter.add(mesh.into_shape());
    for (r, u) in &boxes {
        if r.width() > 44.0 {
            painter.text(r.center(), Align2::CENTER_CENTER, u.to_string(), FontId::monospace(9.0), Color32::WHITE);
        }
    }
    if let Some(p) = response.hover_pos().or(response.interact_pointer_pos()) {
        if let Some(&(_, u)) = boxes.iter().find(|(r, _)| r.contains(p)) {
            if response.clicked() {
                reply.push(Action::Select(Some(u)));
            }
            if response.double_clicked() {
                reply.push(refocus(u));
            }
            let tip = format!(
                "node {u}: {} primitives\nSA {:.4e}\nleaf cost (c_I·SA)·n = {:.4e}\ninterior cost = {:.4e}\nC = {:.4e}\ncollapsible {} · {}\n(double-click to focus)",
                c.primitives[u],
                c.area[u],
                c.cost_leaf[u],
                c.cost_interior[u],
                c.cost[u],
                c.collapsible[u] != 0,
                match c.state[u] {
                    STATE_LEAF => format!("BVH leaf {}", c.new_id[u]),
                    STATE_INTERIOR => format!("BVH node {}", c.new_id[u]),
                    _ => "invalid".into(),
                }
            );
            response.on_hover_text_at_pointer(tip);
        }
    }
    reply
}
