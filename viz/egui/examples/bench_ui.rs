//! Times the debugger's frames without a window: open a trace, then lay out and tessellate one
//! frame per step (egui_kittest, no GPU), selecting a cluster so the window and history are drawn.
//! `cargo run --release --example bench_ui -- TRACE [WIDTHxHEIGHT]` prints one JSON line; the GPU
//! side is not included (`ploc-debugger TRACE --bench` measures the real window).

use std::time::Instant;

use egui_kittest::Harness;
use ploc_debugger::app::Debugger;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().expect("usage: bench_ui TRACE [WIDTHxHEIGHT]");
    let (w, h) = args.get(1).and_then(|s| s.split_once('x')).map_or((1600.0, 1000.0), |(w, h)| (w.parse().unwrap(), h.parse().unwrap()));
    let start = Instant::now();
    let mut d = Debugger::open(std::path::Path::new(path), None);
    let open = start.elapsed().as_secs_f64();
    assert!(d.session.errors.is_empty(), "{:?}", d.session.errors);
    let leaf = d.session.a.as_ref().unwrap().trace.first_leaf() + 1000;
    d.session.select(Some(leaf));
    d.show_timings = false;
    let mut harness = Harness::builder().with_size([w, h]).build_ui_state(|ui, d: &mut Debugger| d.ui(ui), d);
    harness.run();
    let mut times = Vec::new();
    let mut worst = (0.0, String::new());
    for i in 0..harness.state().session.step_count() {
        harness.state_mut().session.go_to(i);
        let t = Instant::now();
        harness.step();
        let dt = t.elapsed().as_secs_f64() * 1e3;
        if dt > worst.0 {
            worst = (dt, harness.state().session.current().unwrap().to_string());
        }
        times.push(dt);
    }
    times.sort_by(f64::total_cmp);
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    println!(
        "{{\"open_seconds\": {open:.3}, \"steps\": {}, \"frame_ms\": {{\"mean\": {mean:.1}, \"median\": {:.1}, \"max\": {:.1}}}, \"slowest_step\": \"{}\"}}",
        times.len(),
        times[times.len() / 2],
        worst.0,
        worst.1
    );
}
