//! What a view answers after drawing a frame: the user's picks, as a list of actions. A view reads
//! the session and never changes it; the window (app.rs) applies the reply with `Session::apply`,
//! so every change to the session goes through one function the tests can drive without egui.

use std::path::PathBuf;

use crate::session::ViewOptions;

#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Go to step i of run A's step list (clamped).
    GoTo(usize),
    StepBy(i64),
    /// Forward or back by whole iterations, landing on an iteration's nearest-neighbour search.
    IterationBy(i64),
    First,
    Last,
    SetPlaying(bool),
    SetSpeed(f32),
    /// Run forward to the next breakpoint.
    Continue,
    /// A step as the user typed it (`mutual_merges:3`, `3`); a bad one becomes the problem line.
    JumpTo(String),
    JumpToDivergence,
    Select(Option<usize>),
    /// A node id as typed in the Select field.
    SelectTyped(String),
    AddNodeBreakpoint(String),
    AddIterationBreakpoint(String),
    RemoveNodeBreakpoint(usize),
    RemoveIterationBreakpoint(usize),
    BreakAtCollapse(bool),
    /// Replace what is open (drag and drop, the Open field).
    Open(PathBuf, Option<PathBuf>),
    /// The Open field's text: `A [B]`.
    OpenTyped(String),
    SetView(ViewOptions),
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Reply {
    pub actions: Vec<Action>,
}

impl Reply {
    pub fn push(&mut self, action: Action) {
        self.actions.push(action);
    }

    /// The reply of one action.
    pub fn of(action: Action) -> Reply {
        Reply { actions: vec![action] }
    }

    /// Append another view's reply (actions apply in the order the views drew).
    pub fn merge(&mut self, other: Reply) {
        self.actions.extend(other.actions);
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// The node the reply selects last, if any (the tests read it).
    pub fn selected(&self) -> Option<usize> {
        self.actions.iter().rev().find_map(|a| if let Action::Select(n) = a { Some(*n) } else { None }).flatten()
    }
}
