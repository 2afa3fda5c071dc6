//! The views. Each is `show(ui, &Session) -> Reply` (scene and strip per side): it reads the
//! session, draws, and answers with what the user picked; it never changes the session (app.rs
//! applies the reply). A view's own widget state (camera, scroll, typed text) is egui memory.

pub mod breakpoints;
pub mod colors;
pub mod diff_panel;
pub mod fields;
pub mod inspector;
pub mod keys;
pub mod layout;
pub mod memory;
pub mod options;
pub mod paint;
pub mod scene;
pub mod status;
pub mod strip;
pub mod timeline;
pub mod toolbar;
pub mod tree;
