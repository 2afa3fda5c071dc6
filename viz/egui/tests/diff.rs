//! The first divergence between two traces, in the order of reference/spec/compare.py: identical
//! runs agree, and a change planted at each step of the pipeline is found at that step, with the
//! message `ploc compare` prints. (tests/test_egui_debugger.py checks the same cases against the
//! Python implementation through `ploc-debugger --first-divergence --json`.)

mod common;

use common::load;
use ploc_debugger::diff::{array_names, first_divergence};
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
        ("morton code", Box::new(|t| t.codes[7] ^= 1), "morton_codes", "code", None, Some(7)),
        ("sort", Box::new(|t| t.order.swap(3, 4)), "sort", "order", None, Some(3)),
        ("leaf box", Box::new(|t| { let n = t.first_leaf() + 5; t.node_lo[n][1] -= 1.0 }), "sort", "leaf lo", None, Some(5)),
        ("clusters", Box::new(move |t| { let o = off(t, 2); t.clusters.swap(o + 1, o + 2) }), "compaction", "clusters", Some(1), Some(1)),
        ("nn", Box::new(move |t| { let o = off(t, 3); t.nn[o + 4] = 0 }), "nearest_neighbours", "nn", Some(3), Some(4)),
        ("distance", Box::new(move |t| { let o = off(t, 1); t.distance[o + 6] = f32::from_bits(t.distance[o + 6].to_bits() + 1) }), "nearest_neighbours", "distance", Some(1), Some(6)),
        ("new node box", Box::new(move |t| {
            let k = 2;
            let (a, b) = (off(t, k), off(t, k + 1));
            let slot = (a..b).find(|&i| t.new_node[i] >= 0).unwrap();
            let node = t.new_node[slot] as usize;
            t.node_hi[node][0] += 1.0;
        }), "mutual_merges", "node hi", Some(2), None),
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
            ("morton_codes", _) => 0,
            ("sort", _) => 1,
            ("nearest_neighbours", Some(k)) => index_of(Step { phase: Phase::NearestNeighbours, iteration: Some(k) }, shown),
            ("mutual_merges", Some(k)) => index_of(Step { phase: Phase::MutualMerges, iteration: Some(k) }, shown),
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
    assert!(d.to_string().starts_with("first divergence at iteration 3, step nearest_neighbours, cluster 4: nn is "), "{d}");
    assert!(d.to_string().ends_with(" in A, 0 in B"), "{d}");
    assert_eq!(d.location(), format!("iterations/nn[{}]", t_offset_plus(3, 4)));
    let (_, d) = diverge(|t| {
        let n = t.first_leaf() + 2;
        t.node_lo[n] = [1.5, 2.0, -0.25];
    });
    assert!(d.to_string().ends_with("in A, [1.5, 2.0, -0.25] in B"), "{d}");
    assert_eq!(d.location(), "nodes/lo[41]");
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
    assert_eq!((d.step.as_str(), d.field.as_str()), ("compaction", "count"), "{d}");
}

/// Flip the lowest bit of element i of a slice; false when i is past its end.
fn flip<T: Copy>(v: &mut [T], i: usize, f: impl Fn(T) -> T) -> bool {
    match v.get_mut(i) {
        Some(x) => {
            *x = f(*x);
            true
        }
        None => false,
    }
}

/// Change scalar element i of the array `name` (rows of three count three elements).
fn mutate(t: &mut Trace, name: &str, i: usize) -> bool {
    let f32s = |v: &mut [f32], i| flip(v, i, |x: f32| f32::from_bits(x.to_bits() ^ 1));
    let i32s = |v: &mut [i32], i| flip(v, i, |x: i32| x ^ 1);
    let c = t.collapse.as_mut();
    match name {
        "frame/exponent" => i32s(std::slice::from_mut(&mut t.exponent), i),
        "morton/frame_lo" => f32s(&mut t.frame_lo, i),
        "morton/frame_hi" => f32s(&mut t.frame_hi, i),
        "morton/frame_scale" => f32s(&mut t.frame_scale, i),
        "morton/codes" => flip(&mut t.codes, i, |x| x ^ 1),
        "sort/order" => i32s(&mut t.order, i),
        "nodes/lo" => f32s(t.node_lo.as_flattened_mut(), i),
        "nodes/hi" => f32s(t.node_hi.as_flattened_mut(), i),
        "nodes/left" => i32s(&mut t.left, i),
        "nodes/right" => i32s(&mut t.right, i),
        "iterations/offsets" => flip(&mut t.offsets, i, |x| x ^ 1),
        "iterations/clusters" => i32s(&mut t.clusters, i),
        "iterations/nn" => i32s(&mut t.nn, i),
        "iterations/distance" => f32s(&mut t.distance, i),
        "iterations/new_node" => i32s(&mut t.new_node, i),
        "iterations/next_position" => i32s(&mut t.next_position, i),
        "bvh/lo" => f32s(t.bvh.lo.as_flattened_mut(), i),
        "bvh/hi" => f32s(t.bvh.hi.as_flattened_mut(), i),
        "bvh/left" => i32s(&mut t.bvh.left, i),
        "bvh/right" => i32s(&mut t.bvh.right, i),
        "bvh/first" => i32s(&mut t.bvh.first, i),
        "bvh/count" => i32s(&mut t.bvh.count, i),
        "bvh/prims" => i32s(&mut t.bvh.prims, i),
        "collapse/primitives" => i32s(&mut c.unwrap().primitives, i),
        "collapse/area" => f32s(&mut c.unwrap().area, i),
        "collapse/cost_leaf" => f32s(&mut c.unwrap().cost_leaf, i),
        "collapse/cost_interior" => f32s(&mut c.unwrap().cost_interior, i),
        "collapse/cost" => f32s(&mut c.unwrap().cost, i),
        "collapse/collapsible" => flip(&mut c.unwrap().collapsible, i, |x| x ^ 1),
        "collapse/state" => flip(&mut c.unwrap().state, i, |x| x ^ 1),
        "collapse/new_id" => i32s(&mut c.unwrap().new_id, i),
        other => panic!("the test does not know array {other}: add it here"),
    }
}

#[test]
fn a_change_to_any_element_of_any_array_is_reported() {
    // Every element of every array of the teaching trace, changed one at a time (its lowest bit).
    let a = load("teaching.trace");
    let names = array_names(&a);
    assert_eq!(names.len(), 31, "{names:?}");
    let mut checked = 0;
    for name in &names {
        let mut i = 0;
        loop {
            let mut b = a.clone();
            if !mutate(&mut b, name, i) {
                break;
            }
            assert!(first_divergence(&a, &b).is_some(), "{name}[{i}] changed, yet the traces were reported identical");
            assert!(first_divergence(&b, &a).is_some(), "{name}[{i}] changed (as A), yet reported identical");
            i += 1;
            checked += 1;
        }
        assert!(i > 0, "{name} is empty");
    }
    assert!(checked > 2000, "{checked} elements");
}

#[test]
fn leaf_children_and_offsets_are_compared() {
    let a = load("teaching.trace");
    let leaf = a.first_leaf() + 3;
    let mut b = a.clone();
    b.left[leaf] = 7;
    let d = first_divergence(&a, &b).expect("a leaf's child link differs");
    assert_eq!(d.to_string(), format!("first divergence at step mutual_merges, entry {leaf}: nodes/left is [-1] in A, [7] in B"));
    assert_eq!(d.location(), format!("nodes/left[{leaf}]"));
    assert_eq!(d.step_index(&a), a.iterations() * 3 + 2, "shown at the last step");

    // The last offset one further than the arrays go.
    let k = a.iterations();
    let mut b = a.clone();
    b.offsets[k] += 1;
    let d = first_divergence(&a, &b).expect("the last offset differs");
    assert_eq!((d.step.as_str(), d.field.as_str(), d.index), ("compaction", "iterations/offsets", Some(k as i64)), "{d}");

    // An array only one trace holds (a newer writer's) is a divergence too.
    let mut b = a.clone();
    b.extra.insert("extra/weights".into(), ploc_debugger::npy::RawArray { descr: "<f4".into(), shape: vec![1], data: vec![0; 4] });
    let d = first_divergence(&a, &b).expect("an extra array");
    assert_eq!(d.to_string(), "first divergence at step arrays: extra/weights present is False in A, True in B");
    let mut c = b.clone();
    c.extra.get_mut("extra/weights").unwrap().data = 1.5f32.to_le_bytes().to_vec();
    let d = first_divergence(&b, &c).expect("an element of an extra array");
    assert_eq!(d.to_string(), "first divergence at step arrays, entry 0: extra/weights is [0.0] in A, [1.5] in B");
    assert_eq!(d.location(), "extra/weights[0]");
}

/// Where slot `slot` of iteration `k` of the teaching fixture sits in iterations/*.
fn t_offset_plus(k: usize, slot: usize) -> usize {
    load("teaching.trace").offsets[k] + slot
}
