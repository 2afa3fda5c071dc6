//! ploc-debugger: step through a recorded PLOC build (Meister and Bittner, TVCG 2018).
//!
//! The library holds everything but the window: reading traces (npy, trace), the step model shared
//! with viz/steps.py (steps), each node's place in the run (lineage), the first divergence between
//! two traces mirroring reference/compare.py (diff), the display-only distance formula mirrored
//! from reference/geometry.py (geometry), and the egui app with its views (app, views). The binary
//! (main.rs) opens a window around `app::Debugger`; the tests drive the same app headless.

pub mod diff;
pub mod geometry;
pub mod lineage;
pub mod npy;
pub mod steps;
pub mod trace;
pub mod app;
pub mod views;
