//! The window's shell around the session: each frame it advances playback to egui's clock, lays
//! out the views (views/layout.rs) and applies their reply. The window (main.rs) and the headless
//! tests (egui_kittest) both drive `Debugger::ui`; everything else lives in session/ and views/.

use std::path::Path;
use std::time::Instant;

use crate::session::Session;
use crate::views::layout;
use crate::views::status::FrameInfo;

pub struct Debugger {
    pub session: Session,
    /// CPU seconds the last frame took (from eframe), for the status bar.
    pub frame_seconds: Option<f32>,
    /// Show open and frame times in the status bar (off for image snapshots, which must not vary).
    pub show_timings: bool,
}

impl Debugger {
    pub fn new(session: Session) -> Debugger {
        Debugger { session, frame_seconds: None, show_timings: true }
    }

    pub fn open(a: &Path, b: Option<&Path>) -> Debugger {
        Debugger::new(Session::open(a, b))
    }

    /// One frame: playback, the views, then what they answered.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let frame = FrameInfo { started: Instant::now(), cpu_seconds: self.frame_seconds, show_timings: self.show_timings };
        self.session.tick(ui.input(|i| i.time));
        if self.session.playback.playing {
            ui.ctx().request_repaint();
        }
        let reply = layout::show(ui, &self.session, &frame);
        if !reply.is_empty() {
            self.session.apply(reply);
            ui.ctx().request_repaint();
        }
    }
}
