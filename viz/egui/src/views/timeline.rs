//! The timeline (egui_plot): clusters and merges per iteration, the current iteration, the
//! lifetime of the selected node, and the first divergence when two runs are open. Clicking or
//! dragging on it jumps to that iteration's search.

use egui::{Color32, Ui};
use egui_plot::{Bar, BarChart, Legend, Line, LineStyle, Plot, PlotPoints, Span, VLine};

use crate::app::{Debugger, Reply, Run};
use crate::steps::{Phase, Step, index_of};
use crate::views::colors::{self, with_alpha};

pub struct TimelineState {
    /// Plot counts on a log10 axis (they fall from N to 1).
    pub log: bool,
}

impl Default for TimelineState {
    fn default() -> Self {
        TimelineState { log: true }
    }
}

fn counts(run: &Run) -> (Vec<f64>, Vec<f64>) {
    let t = &run.trace;
    let clusters = (0..t.iterations()).map(|i| t.cluster_count(i) as f64).collect();
    (clusters, run.merges.iter().map(|&m| m as f64).collect())
}

pub fn show(d: &mut Debugger, ui: &mut Ui) -> Reply {
    let mut reply = Reply::default();
    let Some(a) = d.a.as_ref() else { return reply };
    let k = a.trace.iterations();
    let log = d.timeline.log;
    let y = move |v: f64| if log { v.max(1.0).log10() } else { v };
    let (ca, ma) = counts(a);
    let cb = d.b.as_ref().map(counts);
    let current = match d.current() {
        Some(Step { iteration: Some(i), .. }) => Some(i as f64),
        Some(Step { phase: Phase::Collapse, .. }) => Some(k as f64),
        _ => None,
    };
    ui.horizontal(|ui| {
        ui.label(egui::RichText::new("timeline").strong());
        ui.checkbox(&mut d.timeline.log, "log scale");
        ui.label(egui::RichText::new("click or drag to jump to an iteration").weak().small());
    });
    let plot = Plot::new("timeline")
        .legend(Legend::default())
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .include_x(-0.5)
        .include_x(k as f64 - 0.5)
        .include_y(0.0)
        .x_axis_label("iteration")
        .y_axis_formatter(move |mark, _| if log { format!("{:.0}", 10f64.powf(mark.value)) } else { format!("{:.0}", mark.value) });
    let selection = d.selection.filter(|&s| s < a.trace.node_count());
    let life = selection.map(|s| ((a.lineage.created[s] + 1) as f64, a.lineage.merged[s] as f64));
    let divergence = d.divergence.as_ref().map(|div| div.iteration.unwrap_or(0) as f64);
    let response = plot.show(ui, |p| {
        if let Some((from, to)) = life {
            p.span(Span::new(format!("node {} in the arrays", selection.unwrap_or(0)), from - 0.5..=to + 0.5).fill(with_alpha(colors::SELECTED, 30)));
        }
        let bars: Vec<Bar> = ma.iter().enumerate().map(|(i, &m)| Bar::new(i as f64, y(m)).width(0.6).fill(with_alpha(colors::NEW_NODE, 150))).collect();
        p.bar_chart(BarChart::new("merges (A)", bars).color(colors::NEW_NODE));
        p.line(Line::new("clusters (A)", ca.iter().enumerate().map(|(i, &c)| [i as f64, y(c)]).collect::<PlotPoints>()).color(colors::CLUSTER).width(2.0));
        if let Some((cb, mb)) = &cb {
            p.line(Line::new("clusters (B)", cb.iter().enumerate().map(|(i, &c)| [i as f64, y(c)]).collect::<PlotPoints>()).color(colors::MUTUAL).style(LineStyle::dashed_loose()).width(2.0));
            p.line(Line::new("merges (B)", mb.iter().enumerate().map(|(i, &c)| [i as f64, y(c)]).collect::<PlotPoints>()).color(colors::MUTUAL).style(LineStyle::dotted_dense()));
        }
        if let Some(x) = current {
            p.vline(VLine::new("current", x).color(colors::SELECTED).width(2.0));
        }
        if let Some(x) = divergence {
            p.vline(VLine::new("first divergence", x).color(Color32::from_rgb(200, 30, 30)).style(LineStyle::dashed_dense()).width(1.5));
        }
    });
    let r = &response.response;
    if r.clicked() || r.dragged() {
        if let Some(pos) = r.interact_pointer_pos() {
            let x = response.transform.value_from_position(pos).x.round();
            if k > 0 {
                let it = x.clamp(0.0, (k - 1) as f64) as usize;
                let target = index_of(Step { phase: Phase::Search, iteration: Some(it) }, k);
                if d.current().and_then(|s| s.iteration) != Some(it) {
                    reply.goto = Some(target);
                }
            }
        }
    }
    reply
}
