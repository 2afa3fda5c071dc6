//! A view's own widget state (a camera, a scroll position, the text being typed, texture caches)
//! lives in egui's memory under the view's id, not in the session: the session holds what the user
//! chose, the memory how a widget shows it. A view takes its state out for the frame and puts it back.

use egui::{Id, Ui};

pub fn take<T: Clone + Default + Send + Sync + 'static>(ui: &Ui, id: Id) -> T {
    ui.data_mut(|d| d.remove_temp::<T>(id)).unwrap_or_default()
}

pub fn put<T: Clone + Send + Sync + 'static>(ui: &Ui, id: Id, value: T) {
    ui.data_mut(|d| d.insert_temp(id, value));
}

/// Read a view's state from outside a frame (the tests find where a cluster was drawn).
pub fn peek<T: Clone + Send + Sync + 'static>(ctx: &egui::Context, id: Id) -> Option<T> {
    ctx.data(|d| d.get_temp::<T>(id))
}

/// Which of the two opened runs a view draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    A,
    B,
}

impl Side {
    pub fn run(self, s: &crate::session::Session) -> Option<&crate::session::Run> {
        match self {
            Side::A => s.a.as_ref(),
            Side::B => s.b.as_ref(),
        }
    }

    /// The tag drawn on the view when two runs are open.
    pub fn tag(self, s: &crate::session::Session) -> Option<&'static str> {
        s.b.is_some().then_some(match self {
            Side::A => "A",
            Side::B => "B",
        })
    }

    pub fn index(self) -> usize {
        self as usize
    }
}
