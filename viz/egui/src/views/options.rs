//! The View panel: the scene's projection and Fit, which layers the scene draws, the theme, and
//! the colour legend. The options are the session's (`ViewOptions`); the panel answers with the
//! changed copy.

use egui::Ui;

use crate::session::{Action, Reply, Session, ViewOptions};
use crate::views::{colors, scene};

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    let mut v: ViewOptions = d.view.clone();
    ui.horizontal(|ui| {
        ui.label("projection");
        for (i, (_, _, name)) in scene::AXES.iter().enumerate() {
            if ui.selectable_label(v.axes == i, *name).clicked() {
                v.axes = i;
            }
        }
        if ui.button("Fit").clicked() {
            v.fit = v.fit.wrapping_add(1);
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut v.arrows, "nearest-neighbour arrows");
        ui.checkbox(&mut v.backdrop, "primitives");
        ui.checkbox(&mut v.window, "search window");
    });
    ui.horizontal(|ui| {
        // The theme is egui's own style, not the session's.
        let mut dark = ui.visuals().dark_mode;
        if ui.checkbox(&mut dark, "dark theme").changed() {
            ui.ctx().set_visuals(if dark { egui::Visuals::dark() } else { egui::Visuals::light() });
        }
    });
    colors::legend(ui);
    if v != d.view {
        reply.push(Action::SetView(v));
    }
    reply
}
