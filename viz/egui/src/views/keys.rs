//! The keyboard and dropped files, read as a reply like any view: arrows step, Shift+arrows (and
//! Page Up/Down) jump an iteration, Space plays or pauses, Home and End go to the ends; one or
//! two trace files dropped on the window open as A (and B).

use std::path::PathBuf;

use egui::{Key, Modifiers, Ui};

use crate::session::{Action, Reply, Session};

pub fn show(ui: &mut Ui, d: &Session) -> Reply {
    let mut reply = Reply::default();
    let paths: Vec<PathBuf> = ui.input(|i| i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()).collect());
    match paths.as_slice() {
        [] => {}
        [a] => reply.push(Action::Open(a.clone(), None)),
        [a, b, ..] => reply.push(Action::Open(a.clone(), Some(b.clone()))),
    }
    if ui.ctx().egui_wants_keyboard_input() {
        return reply;
    }
    // Shift+arrow first: consume_key(NONE, ..) would also take a shifted arrow.
    let keys: [(Modifiers, Key, Action); 9] = [
        (Modifiers::SHIFT, Key::ArrowRight, Action::IterationBy(1)),
        (Modifiers::NONE, Key::PageDown, Action::IterationBy(1)),
        (Modifiers::SHIFT, Key::ArrowLeft, Action::IterationBy(-1)),
        (Modifiers::NONE, Key::PageUp, Action::IterationBy(-1)),
        (Modifiers::NONE, Key::ArrowRight, Action::StepBy(1)),
        (Modifiers::NONE, Key::ArrowLeft, Action::StepBy(-1)),
        (Modifiers::NONE, Key::Space, Action::SetPlaying(!d.playback.playing)),
        (Modifiers::NONE, Key::Home, Action::First),
        (Modifiers::NONE, Key::End, Action::Last),
    ];
    for (modifiers, key, action) in keys {
        if ui.input_mut(|i| i.consume_key(modifiers, key)) {
            reply.push(action);
        }
    }
    reply
}
