//! Traces from other implementations: written with writer.rs (and so read back by the debugger's
//! own reader), partial ones opened with the absent arrays derived or marked, and `ploc verify`'s
//! violation report opened as a breakpoint.

use std::path::PathBuf;

use ploc_debugger::diff::first_divergence;
use ploc_debugger::foreign::absent;
use ploc_debugger::session::Session;
use ploc_debugger::trace::Trace;
use ploc_debugger::violation;
use ploc_debugger::writer::TraceWriter;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../build/egui-fixtures").join(name)
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ploc-foreign-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn flat(v: &[[f32; 3]]) -> Vec<f32> {
    v.iter().flatten().copied().collect()
}

/// Every array of a reference trace through the writer: the reader reads back the same run.
#[test]
fn the_writer_round_trips_a_reference_trace() {
    let t = Trace::load(fixture("teaching.trace")).expect("make egui-fixtures writes it");
    let out = temp("copy.trace");
    let mut w = TraceWriter::create(&out, t.primitives).unwrap();
    w.meta_str("execution", &t.execution);
    w.meta_str("created_by", &t.created_by);
    w.meta_str("digest", &t.digest);
    w.meta_raw("config", &t.meta["config"].to_string());
    let (n, m, b) = (t.primitives, t.node_count(), t.bvh.lo.len());
    w.array("frame/exponent", &[t.exponent], &[1]).unwrap();
    w.array("morton/frame_lo", &t.frame_lo, &[3]).unwrap();
    w.array("morton/frame_hi", &t.frame_hi, &[3]).unwrap();
    w.array("morton/frame_scale", &t.frame_scale, &[3]).unwrap();
    w.array("morton/codes", &t.codes, &[n]).unwrap();
    w.array("sort/order", &t.order, &[n]).unwrap();
    w.array("nodes/lo", &flat(&t.node_lo), &[m, 3]).unwrap();
    w.array("nodes/hi", &flat(&t.node_hi), &[m, 3]).unwrap();
    w.array("nodes/left", &t.left, &[m]).unwrap();
    w.array("nodes/right", &t.right, &[m]).unwrap();
    if let Some(c) = &t.collapse {
        w.array("collapse/primitives", &c.primitives, &[m]).unwrap();
        w.array("collapse/area", &c.area, &[m]).unwrap();
        w.array("collapse/cost_leaf", &c.cost_leaf, &[m]).unwrap();
        w.array("collapse/cost_interior", &c.cost_interior, &[m]).unwrap();
        w.array("collapse/cost", &c.cost, &[m]).unwrap();
        w.array("collapse/collapsible", &c.collapsible, &[m]).unwrap();
        w.array("collapse/state", &c.state, &[m]).unwrap();
        w.array("collapse/new_id", &c.new_id, &[m]).unwrap();
    }
    w.array("bvh/lo", &flat(&t.bvh.lo), &[b, 3]).unwrap();
    w.array("bvh/hi", &flat(&t.bvh.hi), &[b, 3]).unwrap();
    for (name, v) in [("bvh/left", &t.bvh.left), ("bvh/right", &t.bvh.right), ("bvh/first", &t.bvh.first), ("bvh/count", &t.bvh.count)] {
        w.array(name, v, &[b]).unwrap();
    }
    w.array("bvh/prims", &t.bvh.prims, &[n]).unwrap();
    for k in 0..t.iterations() {
        let it = t.iteration(k);
        w.iteration(it.len(), Some(it.clusters), Some(it.nn), Some(it.distance), Some(it.new_node), Some(it.next_position)).unwrap();
    }
    assert!(w.array("nodes/parent", &[0i32], &[1]).unwrap_err().contains("not an array of the trace format"));
    assert!(w.array("sort/order", &[0.5f32], &[1]).unwrap_err().contains("is <i4, not <f4"));
    w.finish().unwrap();
    let copy = Trace::load(&out).unwrap();
    assert!(first_divergence(&t, &copy).is_none());
    assert!(absent(&copy.meta).is_empty());
}

/// A trace of sort/order, nodes and nn only: the rest derived or marked, and it steps like the full one.
#[test]
fn a_partial_trace_opens_with_the_absent_arrays_derived_or_marked() {
    let t = Trace::load(fixture("teaching-r2.trace")).expect("make egui-fixtures writes it");
    let out = temp("partial.trace");
    let mut w = TraceWriter::create(&out, t.primitives).unwrap();
    let (n, m) = (t.primitives, t.node_count());
    w.array("sort/order", &t.order, &[n]).unwrap();
    w.array("nodes/lo", &flat(&t.node_lo), &[m, 3]).unwrap();
    w.array("nodes/hi", &flat(&t.node_hi), &[m, 3]).unwrap();
    w.array("nodes/left", &t.left, &[m]).unwrap();
    w.array("nodes/right", &t.right, &[m]).unwrap();
    for k in 0..t.iterations() {
        let it = t.iteration(k);
        w.iteration(it.len(), None, Some(it.nn), None, None, None).unwrap();
    }
    w.finish().unwrap();
    let p = Trace::load(&out).unwrap();
    let gone = absent(&p.meta);
    for name in ["frame/exponent", "morton/codes", "iterations/distance", "iterations/clusters", "bvh/lo", "meta.json config"] {
        assert!(gone.iter().any(|g| g == name), "{name} not marked absent: {gone:?}");
    }
    assert_eq!((p.clusters.clone(), p.new_node.clone(), p.next_position.clone()), (t.clusters.clone(), t.new_node.clone(), t.next_position.clone()));
    assert!(p.distance.iter().all(|d| d.is_nan()));
    let short = temp("short.trace");
    let mut w = TraceWriter::create(&short, 2).unwrap();
    w.array("sort/order", &[1i32, 0], &[2]).unwrap();
    w.finish().unwrap();
    let e = Trace::load(&short).unwrap_err().to_string();
    assert!(e.contains("array nodes/lo is missing") && e.contains("ploc verify"), "{e}");
}

/// `ploc verify --json`'s report: the session opens at the rule's step and iteration, the node selected.
#[test]
fn a_verify_violation_opens_as_a_breakpoint() {
    let report = r#"{"conforms": false, "violation": {"rule": "nn.minimum", "level": 3, "step": "nearest_neighbours",
                     "iteration": 2, "slot": 5, "node": 40, "text": "[nn.minimum] iteration 2, step nearest_neighbours, slot 5"}}"#;
    let v = violation::parse(report).unwrap().unwrap();
    let mut session = Session::open(&fixture("teaching.trace"), None);
    v.apply(&mut session).unwrap();
    assert_eq!(session.current().map(|s| s.to_string()), Some("iteration 2 · nearest_neighbours".into()));
    assert_eq!(session.selection, Some(40));
    assert!(session.breakpoints.nodes.contains(&40) && session.status.contains("nn.minimum"));
    assert!(violation::parse(r#"{"violation": null}"#).unwrap().is_none());
    assert!(violation::parse("[]").is_err());
    let late = violation::parse(r#"{"rule": "nn.window", "step": "nearest_neighbours", "iteration": 999}"#).unwrap().unwrap();
    assert!(late.apply(&mut session).unwrap_err().contains("not in this trace"));
}
