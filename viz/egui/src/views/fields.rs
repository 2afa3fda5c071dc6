//! A labelled one-line text field with a button, the way every typed command (go to a step,
//! select a node, add a breakpoint, open a trace) is entered. The text being typed is the
//! widget's own state (egui memory), not the session's; the field answers with the text when the
//! button is clicked or Enter is pressed in it. The field is labelled by its caption, which is how
//! the UI tests find it.

use egui::{Id, Key, TextEdit, Ui};

use crate::views::memory;

/// Caption, field, button; returns the submitted text.
pub fn submit(ui: &mut Ui, caption: &str, hint: &str, width: f32, button: &str, hover: Option<&str>) -> Option<String> {
    let id = Id::unique(("ploc-field", caption));
    let mut text: String = memory::take(ui, id);
    let label = ui.label(caption);
    let field = ui.add(TextEdit::singleline(&mut text).id(id.with("edit")).hint_text(hint).desired_width(width)).labelled_by(label.id);
    let mut go = ui.button(button);
    if let Some(h) = hover {
        go = go.on_hover_text(h);
    }
    let submitted = go.clicked() || (field.lost_focus() && ui.input(|i| i.key_pressed(Key::Enter)));
    let out = submitted.then(|| text.clone());
    memory::put(ui, id, text);
    out
}
