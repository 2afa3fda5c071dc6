//! The debugger driven headless with egui_kittest (no display, no GPU): stepping, playback,
//! selection from the panel, the scene and the strip, breakpoints, the diff of two runs, and the
//! error page. Widgets are found by their labels, as a user finds them.

mod common;

use std::time::Instant;

use common::{fixture, load};
use egui::{Event, Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use ploc_debugger::app::Debugger;
use ploc_debugger::session::{Run, Session};
use ploc_debugger::steps::{Phase, Step, index_of};
use ploc_debugger::views::memory::Side;
use ploc_debugger::views::{scene, strip};

fn harness(d: Debugger) -> Harness<'static, Debugger> {
    let mut h = Harness::builder().with_size([1400.0, 900.0]).with_theme(egui::Theme::Light).build_ui_state(|ui, d: &mut Debugger| d.ui(ui), d);
    h.run();
    h
}

fn open(name: &str) -> Debugger {
    let d = Debugger::open(&fixture(name), None);
    assert!(d.session.errors.is_empty(), "{:?}", d.session.errors);
    d
}

fn at(d: &Session, phase: Phase, k: usize) -> usize {
    index_of(Step { phase, iteration: Some(k) }, d.iterations())
}

fn click(h: &mut Harness<'_, Debugger>, label: &str) {
    h.get_by_label(label).scroll_to_me();
    h.run();
    h.get_by_label(label).click();
    h.run();
}

/// Type `text` into the field captioned `caption`, replacing what it held, as a user would.
fn type_into(h: &mut Harness<'_, Debugger>, caption: &str, text: &str) {
    h.get_by_label(caption).scroll_to_me();
    h.run();
    h.get_by_label(caption).focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::A);
    h.run();
    h.get_by_label(caption).type_text(text);
    h.run();
}

fn click_at(h: &mut Harness<'_, Debugger>, pos: Pos2) {
    h.event(Event::PointerMoved(pos));
    h.step();
    h.event(Event::PointerButton { pos, button: PointerButton::Primary, pressed: true, modifiers: Modifiers::NONE });
    h.step();
    h.event(Event::PointerButton { pos, button: PointerButton::Primary, pressed: false, modifiers: Modifiers::NONE });
    h.run();
}

#[test]
fn stepping_by_step_and_iteration() {
    let mut h = harness(open("teaching.trace"));
    assert_eq!(h.state().session.step, 0);
    h.get_by_label("morton_codes");
    click(&mut h, "Step ▶");
    assert_eq!(h.state().session.step, 1);
    h.get_by_label("sort");
    click(&mut h, "Iteration ▶▶");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 0));
    h.get_by_label("iteration 0 · nearest_neighbours");
    click(&mut h, "Iteration ▶▶");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 1));
    click(&mut h, "◀ Step");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::Compaction, 0));
    click(&mut h, "◀◀ Iteration");
    assert_eq!(h.state().session.step, 1, "back before iteration 0 is the sort");
    h.key_press(egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().session.step, 2);
    h.key_press_modifiers(Modifiers::SHIFT, egui::Key::ArrowRight);
    h.run();
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 1));
    click(&mut h, "Last ⏭");
    assert_eq!(h.state().session.current().unwrap().phase, Phase::Collapse);
    h.get_by_label("collapse");
    click(&mut h, "⏮ First");
    assert_eq!(h.state().session.step, 0);
}

#[test]
fn jump_to_a_step_or_iteration() {
    let mut h = harness(open("teaching.trace"));
    type_into(&mut h, "Go to", "mutual_merges:3");
    click(&mut h, "Go");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::MutualMerges, 3));
    h.get_by_label("iteration 3 · mutual_merges");
    type_into(&mut h, "Go to", "5");
    click(&mut h, "Go");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 5));
    type_into(&mut h, "Go to", "merge:1");
    click(&mut h, "Go");
    h.get_by_label_contains("unknown step");
    type_into(&mut h, "Go to", "nearest_neighbours:999");
    click(&mut h, "Go");
    h.get_by_label_contains("is not in this trace");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 5));
}

#[test]
fn play_and_pause() {
    let mut h = harness(open("teaching.trace"));
    h.state_mut().session.playback.speed = 8.0;
    h.get_by_label("▶ Play").click();
    h.run_steps(12);
    assert!(h.state().session.playback.playing);
    let moved = h.state().session.step;
    assert!(moved >= 2, "played {moved} steps");
    h.get_by_label("⏸ Pause").click();
    h.run();
    assert!(!h.state().session.playback.playing);
    let stopped = h.state().session.step;
    h.run_steps(8);
    assert_eq!(h.state().session.step, stopped);
}

#[test]
fn breakpoints_stop_playback_and_continue() {
    let mut h = harness(open("teaching.trace"));
    type_into(&mut h, "stop at iteration", "3");
    click(&mut h, "Add iteration breakpoint");
    h.get_by_label("iteration 3 ✖");
    click(&mut h, "Continue ⏩");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 3));
    h.get_by_label_contains("breakpoint: iteration 3");

    // A node breakpoint: the merge that creates the node, the search that pairs it, its merge.
    let (node, created, merged) = {
        let run = h.state().session.a.as_ref().unwrap();
        let l = &run.lineage;
        let node = (0..run.trace.first_leaf()).find(|&u| l.created[u] >= 4 && l.merged[u] > l.created[u] + 1).unwrap();
        (node, l.created[node] as usize, l.merged[node] as usize)
    };
    h.state_mut().session.breakpoints.iterations.clear();
    type_into(&mut h, "stop when node", &node.to_string());
    click(&mut h, "Add node breakpoint");
    click(&mut h, "Continue ⏩");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::MutualMerges, created));
    h.get_by_label_contains(&format!("node {node} is touched at iteration {created} · mutual_merges"));
    click(&mut h, "Continue ⏩");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, merged));

    // Playback stops at a breakpoint too.
    h.state_mut().session.breakpoints.nodes.clear();
    click(&mut h, "⏮ First");
    type_into(&mut h, "stop at iteration", "2");
    click(&mut h, "Add iteration breakpoint");
    h.state_mut().session.playback.speed = 20.0;
    h.get_by_label("▶ Play").click();
    for _ in 0..200 {
        h.step();
        if !h.state().session.playback.playing {
            break;
        }
    }
    assert!(!h.state().session.playback.playing);
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 2));

    // "stop at the collapse".
    h.state_mut().session.breakpoints.iterations.clear();
    click(&mut h, "stop at the collapse");
    assert!(h.state().session.breakpoints.collapse);
    click(&mut h, "Continue ⏩");
    assert_eq!(h.state().session.current().unwrap().phase, Phase::Collapse);
    h.get_by_label_contains("breakpoint: the collapse");
}

#[test]
fn selecting_shows_the_history_and_links_the_views() {
    let mut h = harness(open("teaching.trace"));
    type_into(&mut h, "Go to", "nearest_neighbours:2");
    click(&mut h, "Go");
    type_into(&mut h, "node", "60");
    click(&mut h, "Select");
    assert_eq!(h.state().session.selection, Some(60));
    h.get_by_label("History of node 60");
    let window = {
        let run = h.state().session.a.as_ref().unwrap();
        let (_, s) = run.lineage.holder(&run.trace, 60, 2).unwrap();
        let c = run.trace.cluster_count(2);
        format!("search window: slots {} .. {} (r = 14)", s.saturating_sub(14), (s + 14).min(c - 1))
    };
    h.get_by_label(&window);
    // A history line jumps to its step.
    h.get_by_label_contains("iteration 0 · nearest_neighbours: slot").scroll_to_me();
    h.run();
    h.get_by_label_contains("iteration 0 · nearest_neighbours: slot").click();
    h.run();
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 0));
    // A parent link selects the parent.
    let parent = h.state().session.a.as_ref().unwrap().lineage.parent[60];
    click(&mut h, &format!("node {parent}"));
    assert_eq!(h.state().session.selection, Some(parent as usize));
}

#[test]
fn clicking_the_scene_or_the_strip_selects_a_cluster() {
    let mut h = harness(open("teaching.trace"));
    type_into(&mut h, "Go to", "nearest_neighbours:1");
    click(&mut h, "Go");
    let (node, pos) = {
        let run = h.state().session.a.as_ref().unwrap();
        let t = &run.trace;
        let cam = scene::last_camera(&h.ctx, Side::A).unwrap();
        let array = t.iteration(1).clusters;
        // The cluster whose box is largest on screen, clicked at its centre.
        let node = *array.iter().max_by(|&&a, &&b| {
            let (ra, rb) = (cam.boxed(t.node_lo[a as usize], t.node_hi[a as usize]), cam.boxed(t.node_lo[b as usize], t.node_hi[b as usize]));
            ra.area().total_cmp(&rb.area())
        }).unwrap() as usize;
        (node, cam.boxed(t.node_lo[node], t.node_hi[node]).center())
    };
    click_at(&mut h, pos);
    let chosen = h.state().session.selection.expect("a click on a box selects a cluster");
    {
        let t = &h.state().session.a.as_ref().unwrap().trace;
        let r = scene::last_camera(&h.ctx, Side::A).unwrap().boxed(t.node_lo[chosen], t.node_hi[chosen]);
        assert!(r.expand(2.0).contains(pos), "selected node {chosen} (largest was {node}) lies under the click");
    }
    // The strip: slot 4 of iteration 1's array.
    let pos = strip::slot_center(&h.ctx, Side::A, 4).unwrap();
    click_at(&mut h, pos);
    let want = h.state().session.a.as_ref().unwrap().trace.iteration(1).clusters[4] as usize;
    assert_eq!(h.state().session.selection, Some(want));
    h.get_by_label(&format!("History of node {want}"));
}

#[test]
fn diff_jumps_to_the_first_divergence_and_shows_both_sides() {
    let a = load("teaching.trace");
    let mut b = a.clone();
    let k = 2;
    let slot = 6;
    let o = b.offsets[k];
    b.nn[o + slot] = if b.nn[o + slot] == 0 { 1 } else { 0 };
    b.execution = "planted".into();
    let d = Debugger::new(Session::from_runs(Some(Run::from_trace(a, Instant::now())), Some(Run::from_trace(b, Instant::now()))));
    let mut h = harness(d);
    h.get_by_label("Diff A / B");
    let message = "first divergence at iteration 2, step nearest_neighbours, cluster 6: nn is";
    assert!(h.query_all_by_label_contains(message).count() >= 1);
    click(&mut h, "Jump to first divergence");
    assert_eq!(h.state().session.step, at(&h.state().session, Phase::NearestNeighbours, 2));
    let want = h.state().session.a.as_ref().unwrap().trace.iteration(2).clusters[slot] as usize;
    assert_eq!(h.state().session.selection, Some(want), "the diverging cluster is selected");
    h.get_by_label_contains("at the first divergence: ");

    let same = Debugger::open(&fixture("teaching.trace"), Some(&fixture("teaching-seq.trace")));
    let h = harness(same);
    h.get_by_label("identical: A and B agree on every step, bit for bit");
}

#[test]
fn errors_are_shown_in_the_window() {
    let dir = common::temp_dir("ui-error");
    let mut h = harness(Debugger::open(&dir.join("missing.trace"), None));
    h.get_by_label("The trace could not be opened");
    h.get_by_label_contains("missing.trace: file not found");
    // Opening a good trace from the window replaces the message.
    type_into(&mut h, "trace", &fixture("random.trace").display().to_string());
    click(&mut h, "Open");
    assert!(h.state().session.a.is_some());
    h.get_by_label("morton_codes");
}

#[test]
fn every_step_of_every_fixture_draws() {
    for name in ["teaching.trace", "random.trace", "copies.trace"] {
        let mut d = open(name);
        d.session.select(Some(d.session.a.as_ref().unwrap().trace.first_leaf() + 3));
        let mut h = harness(d);
        let n = h.state().session.step_count();
        for i in 0..n {
            h.state_mut().session.go_to(i);
            h.run();
        }
        assert_eq!(h.state().session.step, n - 1);
    }
}

#[test]
fn a_broken_trace_from_a_buggy_build_still_draws() {
    // What a buggy GPU build could record, within the ranges the loader checks: wrong and
    // self-pointing neighbours, a scrambled compaction, a node created twice, a cycle of children.
    let mut t = load("teaching.trace");
    let k = t.iterations();
    for it in 0..k {
        let (a, b) = (t.offsets[it], t.offsets[it + 1]);
        let next = if it + 1 < k { t.offsets[it + 2] - t.offsets[it + 1] } else { 1 };
        for i in a..b {
            t.nn[i] = (((i - a) * 7 + 3) % (b - a)) as i32;
            t.next_position[i] = if i % 3 == 0 { -1 } else { ((i - a) / 2).min(next - 1) as i32 };
        }
    }
    let o = t.offsets[1];
    t.new_node[o] = t.new_node[t.offsets[0]].max(0);
    t.left[0] = 1;
    t.left[1] = 0;
    let mut d = Debugger::new(Session::from_runs(Some(Run::from_trace(t, Instant::now())), None));
    for node in [0, 1, 5, 50, 78] {
        d.session.select(Some(node));
        let mut h = harness(d);
        for i in 0..h.state().session.step_count() {
            h.state_mut().session.go_to(i);
            h.run();
        }
        d = h.into_state();
    }
}
