//! A few small image snapshots of the views, rendered headless by egui_kittest through wgpu on
//! Mesa's lavapipe (Vulkan on the CPU; Debian package mesa-vulkan-drivers, in .ci/apt-packages.txt).
//! Each renders one view of the teaching fixture at a fixed step, so a view that stops drawing, or
//! draws something else, fails. The reference images are tests/snapshots/*.png; after a deliberate
//! change regenerate them with UPDATE_SNAPSHOTS=1 and look at them.

mod common;

use std::time::Instant;

use common::load;
use egui_kittest::Harness;
use ploc_debugger::app::Run;
use ploc_debugger::steps::{self, Step};
use ploc_debugger::views::{scene, strip, tree};

struct View {
    run: Run,
    step: Step,
    selection: Option<usize>,
    scene: scene::SceneState,
    strip: strip::StripState,
    tree: tree::TreeState,
}

fn render(name: &str, step: &str, selection: usize, draw: fn(&mut egui::Ui, &mut View)) {
    let view = View {
        run: Run::from_trace(load("teaching.trace"), Instant::now()),
        step: steps::parse(step).unwrap(),
        selection: Some(selection),
        scene: scene::SceneState::default(),
        strip: strip::StripState::default(),
        tree: tree::TreeState::default(),
    };
    let mut h = Harness::builder()
        .with_size([480.0, 300.0])
        .with_theme(egui::Theme::Light)
        .build_ui_state(move |ui, v: &mut View| egui::CentralPanel::default().show(ui, |ui| draw(ui, v)).inner, view);
    h.run();
    h.snapshot(name);
}

#[test]
fn scene_with_the_search_window_of_a_cluster() {
    render("scene_search", "search:2", 60, |ui, v| {
        scene::show(ui, &v.run, v.step, v.selection, &mut v.scene, None);
    });
}

#[test]
fn strip_with_the_merges_of_an_iteration() {
    render("strip_merge", "merge:1", 45, |ui, v| {
        strip::show(ui, &v.run, v.step, v.selection, &mut v.strip, None);
    });
}

#[test]
fn the_collapse_on_the_tree() {
    render("tree_collapse", "collapse", 3, |ui, v| {
        tree::show(ui, &v.run, v.selection, &mut v.tree);
    });
}
