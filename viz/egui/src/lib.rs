//! ploc-debugger: step through a recorded PLOC build (Meister and Bittner, TVCG 2018).
//!
//! The library holds everything but the window: reading traces within declared limits (archive,
//! npy, trace; the tables generated from the spec's schemas in schema), the step vocabulary shared with reference/spec/steps.py (steps), each node's place
//! in the run (lineage), the first divergence between two traces mirroring
//! reference/spec/compare.py (diff), the display-only distance formula mirrored from
//! reference/spec/geometry.py (geometry), the egui-free session (runs, playback, breakpoints,
//! selection; session), the views that read it and answer with a reply (views), and the shell that
//! applies the replies each frame (app). The binary (main.rs) opens a window around
//! `app::Debugger`; the tests drive the same app headless.

pub mod archive;
pub mod diff;
pub mod foreign;
pub mod geometry;
pub mod lineage;
pub mod npy;
pub mod schema;
pub mod session;
pub mod steps;
pub mod trace;
pub mod violation;
pub mod writer;
pub mod app;
pub mod views;
