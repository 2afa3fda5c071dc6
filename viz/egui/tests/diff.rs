//! The first divergence between two traces, in the order of reference/compare.py: identical
//! runs agree, and a change planted at each step of the pipeline is found at that step, with the
//! message `ploc compare` prints. (tests/test_egui_debugger.py checks the same cases against the
//! Python implementation through `ploc-debugger --first-divergence --json`.)

mod common;

use common::load;
use ploc_debugger::diff::first_divergence;
use ploc_debugger::steps::{Phase, Step, index_of};
use ploc_debugger::trace::Trace;

fn diverge(edit: impl Fn(&mut Trace)) -> (Trace, ploc_debugger::diff::Divergence) {
    let a = load("teaching.trace");
    let mut b = a.clone();
    edit(&mut b);
    let d = first_divergence(&a, &b).expect("the planted change is found");
    (a, d)
}

#[test]
fn identical_runs_of_two_executions_agree() {
    let (a, b) = (load("teaching.trace"), load("teaching-seq.trace"));
    assert_ne!(a.execution, b.execution);
    assert_eq!(first_divergence(&a, &b), None);
}

#[test]
fn a_different_config_is_an_input_divergence() {
    let d = first_divergence(&load("teaching.trace"), &load("teaching-r2.trace")).unwrap();
    assert_eq!((d.step.as_str(), d.field.as_str(), d.index), ("input", "config", None));
    let m = d.to_string();
    assert!(m.starts_with("first divergence at step input: config is {'c_i': 2.0, 'c_t': 3.0, 'leaves': 'adaptive', "), "{m}");
    assert!(m.contains("'radius': 14, ") && m.contains("} in A, {") && m.contains("'radius': 2, ") && m.ends_with("} in B"), "{m}");
}

#[test]
fn each_step_is_found_where_it_was_planted() {
    let off = |t: &Trace, k: usize| t.offsets[k];
    let cases: Vec<(&str, Box<dyn Fn(&mut Trace)>, &str, &str, Option<usize>, Option<i64>)> = vec![
        ("morton code", Box::new(|t| t.codes[7] ^= 1), "morton", "code", None, Some(7)),
        ("sort", Box::new(|t| t.order.swap(3, 4)), "sort", "order", None, Some(3)),
        ("leaf box", Box::new(|t| { let n = t.first_leaf() + 5; t.node_lo[n][1] -= 1.0 }), "boxes", "leaf lo", None, Some(5)),
        ("clusters", Box::new(move |t| { let o = off(t, 2); t.clusters.swap(o + 1, o + 2) }), "clusters", "clusters", Some(2), Some(1)),
        ("nn", Box::new(move |t| { let o = off(t, 3); t.nn[o + 4] = 0 }), "search", "nn", Some(3), Some(4)),
        ("distance", Box::new(move |t| { let o = off(t, 1); t.distance[o + 6] = f32::from_bits(t.distance[o + 6].to_bits() + 1) }), "search", "distance", Some(1), Some(6)),
        ("new node box", Box::new(move |t| {
            let k = 2;
            let (a, b) = (off(t, k), off(t, k + 1));
            let slot = (a..b).find(|&i| t.new_node[i] >= 0).unwrap();
            let node = t.new_node[slot] as usize;
            t.node_hi[node][0] += 1.0;
        }), "merge", "node hi", Some(2), None),
        ("compaction", Box::new(move |t| { let o = off(t, 4); let k = (o..t.offsets[5]).find(|&i| t.next_position[i] >= 0).unwrap(); t.next_position[k] = -1 }), "compaction", "next_position", Some(4), None),
        ("collapse", Box::new(|t| t.collapse.as_mut().unwrap().cost[9] *= 2.0), "collapse", "cost", None, Some(9)),
        ("bvh", Box::new(|t| t.bvh.prims.swap(0, 1)), "bvh", "prims", None, Some(0)),
    ];
    for (what, edit, step, field, iteration, index) in cases {
        let (a, d) = diverge(edit);
        assert_eq!((d.step.as_str(), d.field.as_str(), d.iteration), (step, field, iteration), "{what}: {d}");
        if index.is_some() {
            assert_eq!(d.index, index, "{what}: {d}");
        }
        // The debugger jumps to the step that shows it.
        let shown = a.iterations();
        let want = match (step, iteration) {
            ("morton", _) => 0,
            ("sort" | "boxes", _) => 1,
            ("clusters" | "search", Some(k)) => index_of(Step { phase: Phase::Search, iteration: Some(k) }, shown),
            ("merge", Some(k)) => index_of(Step { phase: Phase::Merge, iteration: Some(k) }, shown),
            ("compaction", Some(k)) => index_of(Step { phase: Phase::Compaction, iteration: Some(k) }, shown),
            _ => index_of(Step { phase: Phase::Collapse, iteration: None }, shown),
        };
        assert_eq!(d.step_index(&a), want, "{what}");
    }
}

#[test]
fn messages_read_like_ploc_compare() {
    let (_, d) = diverge(|t| {
        let o = t.offsets[3];
        t.nn[o + 4] = 0;
    });
    assert!(d.to_string().starts_with("first divergence at iteration 3, step search, cluster 4: nn is "), "{d}");
    assert!(d.to_string().ends_with(" in A, 0 in B"), "{d}");
    let (_, d) = diverge(|t| {
        let n = t.first_leaf() + 2;
        t.node_lo[n] = [1.5, 2.0, -0.25];
    });
    assert!(d.to_string().ends_with("in A, [1.5, 2.0, -0.25] in B"), "{d}");
    let json = d.to_json();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["b"], serde_json::json!([1.5, 2.0, -0.25]));
    assert_eq!(v["what"], "position");
}

#[test]
fn a_shorter_run_diverges_in_the_iteration_count() {
    let (_, d) = diverge(|t| {
        // Drop the last iteration of B (its arrays stay, only the offsets shrink).
        t.offsets.pop();
    });
    assert_eq!((d.step.as_str(), d.field.as_str()), ("iterations", "count"), "{d}");
}
