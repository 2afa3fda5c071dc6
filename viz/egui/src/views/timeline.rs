//! The timeline: clusters and merges per iteration, the current iteration, the lifetime of the
//! selected node, and the first divergence when two runs are open. Clicking or dragging on it
//! jumps to that iteration's nearest-neighbour search. Painted directly (a few bars, lines and
//! labels), so the debugger needs no plotting crate.

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Ui, pos2, vec2};

use crate::session::{Action, Reply, Run, Session, ViewOptions};
use crate::steps::{Phase, Step, index_of};
use crate::views::colors::{self, with_alpha};

fn counts(run: &Run) -> (Vec<f64>, Vec<f64>) {
    let t = &run.trace;
    let clusters = (0..t.iterations()).map(|i| t.cluster_count(i) as f64).collect();
    (clusters, run.merges.iter().map(|&m| m as f64).collect())
}

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    let Some(a) = d.a.as_ref() else { return reply };
    let k = a.trace.iterations();
    let log = d.view.timeline_log;
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new("timeline").strong());
        let mut on = log;
        if ui.checkbox(&mut on, "log scale").changed() {
            reply.push(Action::SetView(ViewOptions { timeline_log: on, ..d.view.clone() }));
        }
        ui.label(egui::RichText::new("click or drag to jump to an iteration").weak().small());
    });
    let (ca, ma) = counts(a);
    let cb = d.b.as_ref().map(counts);
    let size = ui.available_size().max(vec2(120.0, 60.0));
    let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
    let outer = response.rect;
    let painter = painter.with_clip_rect(outer);
    let text = ui.visuals().text_color();
    let weak = ui.visuals().weak_text_color();
    let plot = Rect::from_min_max(pos2(outer.left() + 44.0, outer.top() + 6.0), pos2(outer.right() - 8.0, outer.bottom() - 18.0));
    painter.rect_filled(plot, 2.0, if ui.visuals().dark_mode { Color32::from_gray(32) } else { Color32::from_gray(248) });

    // Value axis: counts fall from N to 1, so a log10 axis by default.
    let top = ca.iter().chain(ma.iter()).chain(cb.iter().flat_map(|(c, m)| c.iter().chain(m))).fold(1.0f64, |m, &v| m.max(v));
    let f = move |v: f64| if log { v.max(1.0).log10() } else { v };
    let y_max = f(top).max(1e-9) * 1.05;
    let y = |v: f64| plot.bottom() - (f(v) / y_max) as f32 * plot.height();
    let span = k.max(1) as f32;
    let x = |i: f32| plot.left() + (i + 0.5) / span * plot.width();
    let marks: Vec<f64> = if log { (0..=top.log10().floor() as i32).map(|e| 10f64.powi(e)).collect() } else { vec![0.0, (top / 2.0).round(), top] };
    for m in marks {
        let py = y(m);
        painter.line_segment([pos2(plot.left(), py), pos2(plot.right(), py)], Stroke::new(0.5, with_alpha(colors::ARROW, 60)));
        painter.text(pos2(plot.left() - 4.0, py), Align2::RIGHT_CENTER, format!("{m:.0}"), FontId::proportional(10.0), weak);
    }
    let every = k.div_ceil(12).max(1);
    for i in (0..k).step_by(every) {
        painter.text(pos2(x(i as f32), plot.bottom() + 2.0), Align2::CENTER_TOP, i.to_string(), FontId::proportional(10.0), weak);
    }
    painter.text(pos2(plot.right(), plot.bottom() + 2.0), Align2::RIGHT_TOP, "iteration", FontId::proportional(10.0), weak);

    // The selected node's lifetime: the arrays it is a cluster of.
    if let Some(s) = d.selection.filter(|&s| s < a.trace.node_count()) {
        let (from, to) = ((a.lineage.created[s] + 1) as f32, a.lineage.merged[s] as f32);
        let band = Rect::from_min_max(pos2(x(from - 0.5), plot.top()), pos2(x(to + 0.5).min(plot.right()), plot.bottom()));
        painter.rect_filled(band, 0.0, with_alpha(colors::SELECTED, 30));
    }
    // Merges as bars, clusters as a line (A solid, B dashed).
    let w = (plot.width() / span * 0.6).max(1.0);
    for (i, &m) in ma.iter().enumerate() {
        let r = Rect::from_min_max(pos2(x(i as f32) - w / 2.0, y(m)), pos2(x(i as f32) + w / 2.0, plot.bottom()));
        painter.rect_filled(r, 0.0, with_alpha(colors::NEW_NODE, 150));
    }
    let line = |v: &[f64]| -> Vec<Pos2> { v.iter().enumerate().map(|(i, &c)| pos2(x(i as f32), y(c))).collect() };
    painter.add(Shape::line(line(&ca), Stroke::new(2.0, colors::CLUSTER)));
    if let Some((cb, mb)) = &cb {
        painter.extend(Shape::dashed_line(&line(cb), Stroke::new(2.0, colors::MUTUAL), 6.0, 4.0));
        painter.extend(Shape::dashed_line(&line(mb), Stroke::new(1.0, colors::MUTUAL), 2.0, 2.0));
    }
    let current = match d.current() {
        Some(Step { iteration: Some(i), .. }) => Some(i as f32),
        Some(Step { phase: Phase::Collapse, .. }) => Some(k as f32),
        _ => None,
    };
    if let Some(i) = current {
        let px = x(i).min(plot.right());
        painter.line_segment([pos2(px, plot.top()), pos2(px, plot.bottom())], Stroke::new(2.0, colors::SELECTED));
    }
    if let Some(div) = &d.divergence {
        let px = x(div.iteration.unwrap_or(0) as f32);
        painter.extend(Shape::dashed_line(&[pos2(px, plot.top()), pos2(px, plot.bottom())], Stroke::new(1.5, Color32::from_rgb(200, 30, 30)), 5.0, 3.0));
    }
    // Legend, top right.
    let mut entries = vec![("clusters (A)", colors::CLUSTER), ("merges (A)", colors::NEW_NODE)];
    if cb.is_some() {
        entries.extend([("clusters (B)", colors::MUTUAL), ("merges (B)", colors::MUTUAL)]);
    }
    if d.divergence.is_some() {
        entries.push(("first divergence", Color32::from_rgb(200, 30, 30)));
    }
    for (j, (label, color)) in entries.iter().enumerate() {
        let p = pos2(plot.right() - 110.0, plot.top() + 4.0 + 13.0 * j as f32);
        painter.rect_filled(Rect::from_min_size(p + vec2(0.0, 3.0), vec2(10.0, 6.0)), 1.0, *color);
        painter.text(p + vec2(14.0, 0.0), Align2::LEFT_TOP, *label, FontId::proportional(10.0), text);
    }

    if (response.clicked() || response.dragged()) && k > 0 {
        if let Some(pos) = response.interact_pointer_pos() {
            let i = ((pos.x - plot.left()) / plot.width() * span - 0.5).round().clamp(0.0, (k - 1) as f32) as usize;
            if d.current().and_then(|s| s.iteration) != Some(i) {
                reply.push(Action::GoTo(index_of(Step { phase: Phase::NearestNeighbours, iteration: Some(i) }, k)));
            }
        }
    }
    reply
}
