//! The views. Each takes a run, the current step and the shared selection, draws, and answers
//! with what the user picked (a node to select, a step to go to).

pub mod colors;
pub mod inspector;
pub mod paint;
pub mod scene;
pub mod strip;
pub mod timeline;
pub mod tree;
