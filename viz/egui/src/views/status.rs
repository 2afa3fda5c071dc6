//! The status bar (why playback stopped, what the last command did, the frame and open times) and
//! the page shown instead of the views when a trace could not be opened.

use std::time::Instant;

use egui::{Color32, RichText, Ui};

use crate::session::Session;

/// What the window knows about the frame being drawn (the session does not).
#[derive(Clone, Copy, Debug)]
pub struct FrameInfo {
    pub started: Instant,
    /// CPU seconds the previous frame took (from eframe), when known.
    pub cpu_seconds: Option<f32>,
    /// Show open and frame times (off for image snapshots, which must not vary).
    pub show_timings: bool,
}

pub fn status_bar(ui: &mut Ui, d: &Session, frame: &FrameInfo) {
    ui.horizontal(|ui| {
        ui.label(&d.status);
        if !frame.show_timings {
            return;
        }
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            let ui_ms = frame.started.elapsed().as_secs_f64() * 1e3;
            let text = match frame.cpu_seconds {
                Some(s) => format!("frame {:.1} ms (ui {ui_ms:.1} ms)", s * 1e3),
                None => format!("ui {ui_ms:.1} ms"),
            };
            ui.label(RichText::new(text).weak());
            if let Some(a) = &d.a {
                ui.label(RichText::new(format!("opened in {:.2} s", a.load_seconds)).weak());
            }
        });
    });
}

pub fn error_page(ui: &mut Ui, d: &Session) {
    ui.add_space(24.0);
    ui.heading(RichText::new("The trace could not be opened").color(Color32::from_rgb(200, 30, 30)));
    ui.add_space(8.0);
    for e in &d.errors {
        ui.label(RichText::new(e).monospace());
    }
    ui.add_space(16.0);
    ui.label("Write a trace with `ploc trace SCENE -o FILE.trace`, then open it here: drop the file on this window or type its path above.");
}
