//! A few small image snapshots of the views, laid out headless by egui_kittest and rasterised by
//! the tests' own software renderer (common/render.rs: no GPU, no driver). Each renders one view of
//! the teaching fixture at a fixed step, so a view that stops drawing, or draws something else,
//! fails. The reference images are tests/snapshots/*.png; after a deliberate change regenerate them
//! with UPDATE_SNAPSHOTS=1 and look at them.

mod common;
#[path = "common/render.rs"]
mod render;

use std::time::Instant;

use common::load;
use egui_kittest::Harness;
use ploc_debugger::session::{Action, Reply, Run, Session};
use ploc_debugger::views::memory::Side;
use ploc_debugger::views::{scene, strip, tree};

/// One view of the teaching fixture at `step` with `selection`, drawn from a session as the window
/// draws it; the reply is applied so a view that answers (none should, unclicked) shows it.
fn render(name: &str, step: &str, selection: usize, draw: fn(&mut egui::Ui, &Session) -> Reply) {
    let textures = render::Textures::default();
    let mut session = Session::from_runs(Some(Run::from_trace(load("teaching.trace"), Instant::now())), None);
    session.apply(Reply { actions: vec![Action::JumpTo(step.into()), Action::Select(Some(selection))] });
    assert_eq!(session.problem, None);
    let mut h = Harness::builder().with_size([480.0, 300.0]).with_theme(egui::Theme::Light).renderer(textures.clone()).build_ui_state(
        move |ui, s: &mut Session| {
            let reply = egui::CentralPanel::default().show(ui, |ui| draw(ui, s)).inner;
            s.apply(reply);
        },
        session,
    );
    h.run();
    let output = h.output();
    let ppp = output.pixels_per_point;
    let primitives = h.ctx.tessellate(output.shapes.clone(), ppp);
    let picture = render::rasterise(&primitives, &textures, (480.0 * ppp) as usize, (300.0 * ppp) as usize, ppp);
    // A view that draws nothing leaves the panel's one background colour: not a picture.
    let colours: std::collections::BTreeSet<[u8; 4]> = picture.bytes().chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    assert!(colours.len() > 20, "{name}: only {} colours drawn", colours.len());
    render::check_snapshot(name, &picture);
}

#[test]
fn scene_with_the_search_window_of_a_cluster() {
    render("scene_search", "nearest_neighbours:2", 60, |ui, s| scene::show(ui, s, Side::A));
}

#[test]
fn strip_with_the_merges_of_an_iteration() {
    render("strip_merge", "mutual_merges:1", 45, |ui, s| strip::show(ui, s, Side::A));
}

#[test]
fn the_collapse_on_the_tree() {
    render("tree_collapse", "collapse", 3, tree::show);
}
