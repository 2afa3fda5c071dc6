//! Write a small foreign trace with the Rust writer (ploc_debugger::writer), for the Python tests
//! to read back and verify: four unit boxes on the x axis, PLOC with radius 1 and the paper's
//! tie rule, recorded as an outsider would (no Morton codes, distances in input coordinates).
//!
//!     write_trace OUT.trace

use ploc_debugger::writer::TraceWriter;

fn main() -> Result<(), String> {
    let out = std::env::args().nth(1).ok_or("usage: write_trace OUT.trace")?;
    let xs = [0.0f32, 1.5, 5.0, 6.5];
    let mut w = TraceWriter::create(&out, 4)?;
    w.meta_str("execution", "write_trace.rs");
    w.meta_raw("config", r#"{"radius": 1, "ties": "paper", "leaves": "1"}"#);
    w.meta_raw("choices", r#"{"frame": "input", "morton": "unrecorded", "ties": "paper", "radius": 1}"#);
    w.array("sort/order", &[0i32, 1, 2, 3], &[4])?;
    // Nodes: the root 0 = (1, 2); 1 = leaves (3, 4) and 2 = leaves (5, 6), made in iteration 0.
    let mut lo = vec![0.0f32; 21];
    let mut hi = vec![0.0f32; 21];
    let boxes: Vec<([f32; 3], [f32; 3])> = xs.iter().map(|&x| ([x, 0.0, 0.0], [x + 1.0, 1.0, 1.0])).collect();
    let union = |a: ([f32; 3], [f32; 3]), b: ([f32; 3], [f32; 3])| {
        ([a.0[0].min(b.0[0]), a.0[1].min(b.0[1]), a.0[2].min(b.0[2])], [a.1[0].max(b.1[0]), a.1[1].max(b.1[1]), a.1[2].max(b.1[2])])
    };
    let n1 = union(boxes[0], boxes[1]);
    let n2 = union(boxes[2], boxes[3]);
    let nodes = [union(n1, n2), n1, n2, boxes[0], boxes[1], boxes[2], boxes[3]];
    for (v, (l, h)) in nodes.iter().enumerate() {
        lo[3 * v..3 * v + 3].copy_from_slice(l);
        hi[3 * v..3 * v + 3].copy_from_slice(h);
    }
    w.array("nodes/lo", &lo, &[7, 3])?;
    w.array("nodes/hi", &hi, &[7, 3])?;
    w.array("nodes/left", &[1i32, 3, 5, -1, -1, -1, -1], &[7])?;
    w.array("nodes/right", &[2i32, 4, 6, -1, -1, -1, -1], &[7])?;
    w.iteration(4, Some(&[3, 4, 5, 6]), Some(&[1, 0, 3, 2]), Some(&[12.0, 12.0, 12.0, 12.0]), Some(&[1, -1, 2, -1]), Some(&[0, -1, 1, -1]))?;
    w.iteration(2, Some(&[1, 2]), Some(&[1, 0]), Some(&[32.0, 32.0]), Some(&[0, -1]), Some(&[0, -1]))?;
    w.finish()
}
