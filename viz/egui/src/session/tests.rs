//! The session without egui: navigation, playback against a fake clock, breakpoints, selection and
//! the reply actions, on a four-primitive run written out by hand (two iterations: slots (0, 1)
//! and (2, 3) merge into nodes 2 and 1, then 2 and 1 merge into the root 0).

use std::path::PathBuf;
use std::time::Instant;

use super::*;
use crate::trace::{Bvh, Collapse, Config, Trace};

fn tiny() -> Trace {
    let lo: Vec<[f32; 3]> = vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]];
    let hi: Vec<[f32; 3]> = lo.iter().enumerate().map(|(u, l)| [if u == 0 { 3.5 } else if u == 1 { 3.5 } else if u == 2 { 1.5 } else { l[0] + 0.5 }, 1.0, 0.0]).collect();
    Trace {
        path: PathBuf::from("tiny.trace"),
        meta: serde_json::json!({"config": {}, "primitives": 4}),
        execution: "hand".into(),
        created_by: String::new(),
        digest: String::new(),
        config: Config { radius: 1, leaves: "adaptive".into(), ..Config::default() },
        primitives: 4,
        exponent: 0,
        frame_lo: [0.25, 0.5, 0.0],
        frame_hi: [3.25, 0.5, 0.0],
        frame_scale: [1.0, 0.0, 0.0],
        codes: vec![0, 1, 2, 3],
        order: vec![0, 1, 2, 3],
        node_lo: lo,
        node_hi: hi,
        left: vec![2, 5, 3, -1, -1, -1, -1],
        right: vec![1, 6, 4, -1, -1, -1, -1],
        offsets: vec![0, 4, 6],
        clusters: vec![3, 4, 5, 6, 2, 1],
        nn: vec![1, 0, 3, 2, 1, 0],
        distance: vec![3.0, 3.0, 3.0, 3.0, 7.0, 7.0],
        new_node: vec![2, -1, 1, -1, 0, -1],
        next_position: vec![0, -1, 1, -1, 0, -1],
        collapse: Some(Collapse {
            primitives: vec![4, 2, 2, 1, 1, 1, 1],
            area: vec![7.0; 7],
            cost_leaf: vec![1.0; 7],
            cost_interior: vec![2.0; 7],
            cost: vec![1.0; 7],
            collapsible: vec![0, 1, 1, 1, 1, 1, 1],
            state: vec![1, 2, 2, 0, 0, 0, 0],
            new_id: vec![0, 2, 1, -1, -1, -1, -1],
        }),
        bvh: Bvh {
            lo: vec![[0.0; 3]; 3],
            hi: vec![[3.5, 1.0, 0.0]; 3],
            left: vec![1, -1, -1],
            right: vec![2, -1, -1],
            first: vec![0, 0, 2],
            count: vec![0, 2, 2],
            prims: vec![0, 1, 2, 3],
        },
        triangles: None,
        extra: Default::default(),
    }
}

fn session() -> Session {
    Session::from_runs(Some(Run::from_trace(tiny(), Instant::now())), None)
}

fn name(s: &Session) -> String {
    s.current().unwrap().to_string()
}

#[test]
fn steps_and_iterations() {
    let mut s = session();
    assert_eq!(s.step_count(), 9);
    assert_eq!(name(&s), "morton_codes");
    s.apply(Reply::of(Action::StepBy(1)));
    assert_eq!(name(&s), "sort");
    s.apply(Reply::of(Action::IterationBy(1)));
    assert_eq!(name(&s), "iteration 0 · nearest_neighbours");
    s.apply(Reply::of(Action::IterationBy(1)));
    assert_eq!(name(&s), "iteration 1 · nearest_neighbours");
    s.apply(Reply::of(Action::IterationBy(1)));
    assert_eq!(name(&s), "collapse", "past the last iteration is the last step");
    s.apply(Reply::of(Action::StepBy(100)));
    assert_eq!(s.step, 8, "clamped at the end");
    s.apply(Reply::of(Action::IterationBy(-1)));
    assert_eq!(name(&s), "iteration 1 · nearest_neighbours");
    s.apply(Reply::of(Action::StepBy(-1)));
    assert_eq!(name(&s), "iteration 0 · compaction");
    s.apply(Reply::of(Action::IterationBy(-1)));
    assert_eq!(name(&s), "sort", "back before iteration 0 is the sort");
    s.apply(Reply::of(Action::StepBy(-5)));
    assert_eq!(s.step, 0);
    s.apply(Reply::of(Action::Last));
    assert!(s.at_end());
    s.apply(Reply::of(Action::First));
    assert!(s.at_start());
}

#[test]
fn typed_steps_jump_or_explain() {
    let mut s = session();
    s.apply(Reply::of(Action::JumpTo("mutual_merges:1".into())));
    assert_eq!(name(&s), "iteration 1 · mutual_merges");
    assert_eq!(s.problem, None);
    s.apply(Reply::of(Action::JumpTo("compaction:7".into())));
    assert_eq!(s.problem.as_deref(), Some("step iteration 7 · compaction is not in this trace (2 iterations)"));
    assert_eq!(name(&s), "iteration 1 · mutual_merges", "a bad step does not move");
    s.apply(Reply::of(Action::JumpTo("merge:1".into())));
    assert!(s.problem.as_deref().unwrap().starts_with("unknown step \"merge:1\": expected one of morton_codes, sort,"));
    s.apply(Reply::of(Action::JumpTo("0".into())));
    assert_eq!(name(&s), "iteration 0 · nearest_neighbours");
    assert_eq!(s.problem, None);
}

#[test]
fn playback_follows_the_clock_and_stops_at_the_end() {
    let mut s = session();
    s.apply(Reply { actions: vec![Action::SetSpeed(10.0), Action::SetPlaying(true)] });
    assert!(s.playback.playing);
    let mut now = 0.0;
    s.tick(now);
    assert_eq!(s.step, 0, "the first step comes one period after starting");
    while s.playback.playing && now < 10.0 {
        now += 0.1;
        s.tick(now);
    }
    assert!(s.at_end());
    assert_eq!(s.status, "played to the last step");
    assert!((now - 0.8).abs() < 1e-9, "eight steps at 10 steps/s take 0.8 s, took {now}");
    // At the end, play does not start.
    s.apply(Reply::of(Action::SetPlaying(true)));
    assert!(!s.playback.playing);
}

#[test]
fn breakpoints_stop_playback_and_continue() {
    let mut s = session();
    s.apply(Reply::of(Action::AddIterationBreakpoint("1".into())));
    assert!(s.breakpoints.iterations.contains(&1));
    s.apply(Reply::of(Action::Continue));
    assert_eq!(name(&s), "iteration 1 · nearest_neighbours");
    assert_eq!(s.status, "stopped at iteration 1 · nearest_neighbours: breakpoint: iteration 1");
    s.apply(Reply::of(Action::RemoveIterationBreakpoint(1)));

    // Node 2 is made by iteration 0's merge, finds its mutual pair in iteration 1's search and is
    // consumed by iteration 1's merge.
    s.apply(Reply { actions: vec![Action::First, Action::AddNodeBreakpoint("2".into())] });
    let mut stops = Vec::new();
    while !s.at_end() {
        s.apply(Reply::of(Action::Continue));
        stops.push(name(&s));
    }
    assert_eq!(stops, ["iteration 0 · mutual_merges", "iteration 1 · nearest_neighbours", "iteration 1 · mutual_merges", "collapse"]);

    // Playback stops at a breakpoint too.
    s.apply(Reply { actions: vec![Action::RemoveNodeBreakpoint(2), Action::First, Action::BreakAtCollapse(true), Action::SetPlaying(true)] });
    for t in 0..100 {
        s.tick(t as f64);
    }
    assert!(!s.playback.playing);
    assert_eq!(s.status, "stopped at collapse: breakpoint: the collapse");

    // Bad input explains itself and adds nothing.
    s.apply(Reply::of(Action::AddNodeBreakpoint("7".into())));
    assert_eq!(s.problem.as_deref(), Some("no node \"7\" to break on"));
    s.apply(Reply::of(Action::AddIterationBreakpoint("x".into())));
    assert_eq!(s.problem.as_deref(), Some("no iteration \"x\": the trace has 0 .. 1"));
    assert!(s.breakpoints.nodes.is_empty() && s.breakpoints.iterations.is_empty());
}

#[test]
fn selection_is_checked_against_the_tree() {
    let mut s = session();
    s.apply(Reply::of(Action::Select(Some(5))));
    assert_eq!(s.selection, Some(5));
    s.apply(Reply::of(Action::Select(Some(7))));
    assert_eq!(s.selection, None, "node 7 does not exist (M = 7)");
    s.apply(Reply::of(Action::SelectTyped(" 3 ".into())));
    assert_eq!(s.selection, Some(3));
    s.apply(Reply::of(Action::SelectTyped("root".into())));
    assert_eq!(s.problem.as_deref(), Some("no node \"root\": ids are 0 .. 6"));
    assert_eq!(s.selection, Some(3));
    let reply = Reply { actions: vec![Action::Select(Some(1)), Action::GoTo(2), Action::Select(Some(4))] };
    assert_eq!(reply.selected(), Some(4));
}

#[test]
fn two_runs_diverge_and_the_jump_selects_the_cluster() {
    let a = tiny();
    let mut b = tiny();
    b.nn[4 + 1] = 1; // iteration 1, slot 1 points at itself in B
    let mut s = Session::from_runs(Some(Run::from_trace(a, Instant::now())), Some(Run::from_trace(b, Instant::now())));
    assert!(s.status.starts_with("A and B diverge: first divergence at iteration 1, step nearest_neighbours, cluster 1: nn is 0 in A, 1 in B"), "{}", s.status);
    s.apply(Reply::of(Action::JumpToDivergence));
    assert_eq!(name(&s), "iteration 1 · nearest_neighbours");
    assert_eq!(s.selection, Some(1), "slot 1 of iteration 1 holds node 1");
    let same = Session::from_runs(Some(Run::from_trace(tiny(), Instant::now())), Some(Run::from_trace(tiny(), Instant::now())));
    assert_eq!(same.divergence, None);
}

#[test]
fn a_missing_trace_leaves_an_error_and_no_run() {
    let mut s = Session::open(std::path::Path::new("/nonexistent/a.trace"), None);
    assert!(s.a.is_none());
    assert_eq!(s.errors, ["/nonexistent/a.trace: file not found"]);
    s.apply(Reply { actions: vec![Action::StepBy(1), Action::Continue, Action::SetPlaying(true), Action::JumpToDivergence] });
    assert_eq!(s.step, 0);
    assert!(!s.playback.playing);
    s.apply(Reply::of(Action::SetView(ViewOptions { arrows: false, ..s.view.clone() })));
    assert!(!s.view.arrows);
}
