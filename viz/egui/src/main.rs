//! `ploc-debugger TRACE [TRACE_B]`: open a recorded PLOC run (or two, to diff them) in a window.
//!
//! Options: `--step STEP` (e.g. `mutual_merges:3`) and `--select NODE` set where it opens;
//! `--violation REPORT.json` (`ploc verify --json`'s report) opens at its first broken rule, the node
//! selected and a breakpoint set on it (violation.rs); `--check` opens
//! the trace(s) without a window and prints a summary (and the first divergence of two);
//! `--first-divergence [--json]` prints only that, as `ploc compare` does; `--bench` steps through
//! every step in the window, one per frame, and prints the timings as JSON; `--screenshot FILE`
//! (or $PLOC_DEBUGGER_SCREENSHOT, which passes through `ploc debug`) writes the window's rendered
//! pixels, read back from the GPU a few frames after it opens, as a binary PPM, then closes it. A
//! trace that cannot be opened is named on stderr (exit status 2) and, in the window, shown as a
//! message.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use ploc_debugger::app::Debugger;
use ploc_debugger::diff::first_divergence;
use ploc_debugger::session::{Run, Session};
use ploc_debugger::steps;

const USAGE: &str = "usage: ploc-debugger TRACE [TRACE_B] [--step STEP] [--select NODE] [--violation REPORT.json] [--size WxH]
                     [--check | --first-divergence [--json] | --bench | --screenshot FILE.ppm]";

#[derive(Default)]
struct Args {
    traces: Vec<PathBuf>,
    step: Option<String>,
    select: Option<usize>,
    violation: Option<PathBuf>,
    size: Option<(f32, f32)>,
    check: bool,
    divergence: bool,
    json: bool,
    bench: bool,
    screenshot: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args::default();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "-h" | "--help" => {
                println!("{USAGE}");
                std::process::exit(0);
            }
            "--step" => args.step = Some(value("--step")?),
            "--violation" => args.violation = Some(PathBuf::from(value("--violation")?)),
            "--select" => args.select = Some(value("--select")?.parse().map_err(|_| "--select needs a node id".to_string())?),
            "--size" => {
                let v = value("--size")?;
                let (w, h) = v.split_once('x').ok_or("--size is WIDTHxHEIGHT, e.g. 1400x900")?;
                args.size = Some((w.parse().map_err(|_| "bad --size width")?, h.parse().map_err(|_| "bad --size height")?));
            }
            "--check" => args.check = true,
            "--first-divergence" => args.divergence = true,
            "--json" => args.json = true,
            "--bench" => args.bench = true,
            "--screenshot" => args.screenshot = Some(PathBuf::from(value("--screenshot")?)),
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            _ => args.traces.push(PathBuf::from(a)),
        }
    }
    if args.screenshot.is_none() {
        args.screenshot = std::env::var_os("PLOC_DEBUGGER_SCREENSHOT").filter(|v| !v.is_empty()).map(PathBuf::from);
    }
    match args.traces.len() {
        1 | 2 => Ok(args),
        0 => Err("no trace given".into()),
        _ => Err("at most two traces (A and B)".into()),
    }
}

fn main() -> ExitCode {
    let started = Instant::now();
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("ploc-debugger: error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    if args.check || args.divergence {
        return headless(&args);
    }
    let mut debugger = Debugger::open(&args.traces[0], args.traces.get(1).map(PathBuf::as_path));
    let session = &mut debugger.session;
    for e in &session.errors {
        eprintln!("ploc-debugger: error: {e}");
    }
    let failed = !session.errors.is_empty();
    if let Some(run) = &session.a {
        let absent = ploc_debugger::foreign::absent(&run.trace.meta);
        if !absent.is_empty() {
            session.status = format!("absent from this trace (shown as 0 / NaN, or derived from nn): {}", absent.join(", "));
        }
    }
    if let Some(step) = &args.step {
        if let Err(e) = steps::parse(step).and_then(|s| session.jump_to_step(s)) {
            eprintln!("ploc-debugger: error: --step: {e}");
            return ExitCode::from(2);
        }
    }
    if args.select.is_some() {
        session.select(args.select);
    }
    if let Some(path) = &args.violation {
        match read_violation(path).and_then(|v| v.map_or(Ok(()), |v| v.apply(session))) {
            Ok(()) => {}
            Err(e) => {
                eprintln!("ploc-debugger: error: --violation {}: {e}", path.display());
                return ExitCode::from(2);
            }
        }
    }
    let title = format!("ploc-debugger — {}", args.traces.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(" vs "));
    let (w, h) = args.size.unwrap_or((1440.0, 900.0));
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_title(title).with_inner_size([w, h]),
        glow_options: eframe::egui_glow::GlowConfiguration { vsync: !args.bench, ..Default::default() },
        ..Default::default()
    };
    let bench = args.bench.then(|| Bench { started, last: None, frames: Vec::new(), first_frame: None, reported: false });
    let screenshot = args.screenshot.clone().map(|path| Screenshot { path, frames: 0, image: Arc::new(Mutex::new(None)), result: Arc::new(Mutex::new(None)) });
    let result_of_shot = screenshot.as_ref().map(|s| Arc::clone(&s.result));
    let result = eframe::run_native(
        "ploc-debugger",
        options,
        Box::new(move |cc| {
            cc.egui_ctx.set_visuals(egui::Visuals::light());
            Ok(Box::new(App { debugger, bench, screenshot }))
        }),
    );
    if let Some(shot) = result_of_shot.and_then(|r| r.lock().ok().and_then(|mut r| r.take())) {
        if let Err(e) = shot {
            eprintln!("ploc-debugger: error: --screenshot: {e}");
            return ExitCode::from(2);
        }
    }
    if let Err(e) = result {
        eprintln!("ploc-debugger: cannot open a window ({e}); `ploc-debugger TRACE --check` works without a display");
        return ExitCode::from(1);
    }
    if failed { ExitCode::from(2) } else { ExitCode::SUCCESS }
}

/// The first broken rule of a `ploc verify --json` report, None when the trace conforms.
fn read_violation(path: &Path) -> Result<Option<ploc_debugger::violation::Violation>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    ploc_debugger::violation::parse(&text)
}

/// --check and --first-divergence: open, report, exit (0 fine / identical, 1 diverge, 2 error).
fn headless(args: &Args) -> ExitCode {
    let mut runs = Vec::new();
    for path in &args.traces {
        match Run::open(path) {
            Ok(run) => runs.push(run),
            Err(e) => {
                eprintln!("ploc-debugger: error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if args.check {
        for run in &runs {
            let t = &run.trace;
            println!(
                "{}: {} trace, {} primitives, {} iterations, {} steps{}, opened in {:.3} s",
                t.path.display(),
                t.execution,
                t.primitives,
                t.iterations(),
                run.steps.len(),
                if t.collapse.is_some() { " (with collapse)" } else { "" },
                run.load_seconds
            );
            let absent = ploc_debugger::foreign::absent(&t.meta);
            if !absent.is_empty() {
                println!("  absent: {} (placeholders, or derived from nn by the rules of PLOC)", absent.join(", "));
            }
        }
        if let Some(path) = &args.violation {
            match read_violation(path) {
                Ok(Some(v)) => {
                    let mut session = Session::open(&args.traces[0], None);
                    if let Err(e) = v.apply(&mut session) {
                        eprintln!("ploc-debugger: error: --violation {}: {e}", path.display());
                        return ExitCode::from(2);
                    }
                    let at = session.current().map(|s| s.to_string()).unwrap_or_default();
                    let node = session.selection.map_or(String::new(), |n| format!(", node {n} selected, breakpoint set"));
                    println!("violation {}: opens at {at}{node}", v.rule);
                }
                Ok(None) => println!("violation: none (the report says the trace conforms)"),
                Err(e) => {
                    eprintln!("ploc-debugger: error: --violation {}: {e}", path.display());
                    return ExitCode::from(2);
                }
            }
        }
    }
    let [a, b] = match runs.as_slice() {
        [a, b] => [a, b],
        _ => {
            if args.divergence {
                eprintln!("ploc-debugger: error: --first-divergence needs two traces");
                return ExitCode::from(2);
            }
            return ExitCode::SUCCESS;
        }
    };
    let d = first_divergence(&a.trace, &b.trace);
    match (&d, args.json) {
        (Some(d), true) => println!("{{\"identical\": false, \"divergence\": {}}}", d.to_json()),
        (None, true) => println!("{{\"identical\": true, \"divergence\": null}}"),
        (Some(d), false) => println!("{} (A) vs {} (B): {d}", a.trace.execution, b.trace.execution),
        (None, false) => println!("identical: {} and {} traces agree on every step", a.trace.execution, b.trace.execution),
    }
    if d.is_some() { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

struct Bench {
    started: Instant,
    last: Option<Instant>,
    /// (wall seconds since the previous frame, CPU seconds of the previous frame) per step.
    frames: Vec<(f64, f32)>,
    first_frame: Option<f64>,
    reported: bool,
}

/// --screenshot: ask for the pixels a few frames in (fonts uploaded, layout settled), write them.
struct Screenshot {
    path: PathBuf,
    frames: u32,
    image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    result: Arc<Mutex<Option<Result<(), String>>>>,
}

/// A binary PPM (P6): "P6 W H 255" and the RGB bytes, written beside the target and renamed into place.
fn write_ppm(path: &Path, image: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = image.size;
    let mut bytes = format!("P6\n{w} {h}\n255\n").into_bytes();
    bytes.extend(image.pixels.iter().flat_map(|c| [c.r(), c.g(), c.b()]));
    let tmp = path.with_extension("ppm.tmp");
    std::fs::write(&tmp, &bytes).and_then(|_| std::fs::rename(&tmp, path)).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: {e}", path.display())
    })
}

struct App {
    debugger: Debugger,
    bench: Option<Bench>,
    screenshot: Option<Screenshot>,
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        self.debugger.frame_seconds = frame.info().cpu_usage;
        if let Some(b) = &mut self.bench {
            let now = Instant::now();
            b.first_frame.get_or_insert(now.duration_since(b.started).as_secs_f64());
            if let Some(last) = b.last {
                b.frames.push((now.duration_since(last).as_secs_f64(), frame.info().cpu_usage.unwrap_or(0.0)));
            }
            b.last = Some(now);
            // Two frames to settle (fonts, first upload), then one step per frame.
            if b.frames.len() >= 2 {
                let session = &mut self.debugger.session;
                if session.at_end() {
                    if !b.reported {
                        report(b, session);
                        b.reported = true;
                    }
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                } else {
                    session.step_by(1);
                }
            }
            ui.ctx().request_repaint();
        }
        self.debugger.ui(ui);
        if let Some(shot) = &mut self.screenshot {
            shot.frames += 1;
            if shot.frames == 4 {
                let slot = Arc::clone(&shot.image);
                ui.ctx().request_screenshot(move |image| {
                    if let Ok(mut s) = slot.lock() {
                        *s = Some(image);
                    }
                });
            }
            let taken = shot.image.lock().ok().and_then(|mut s| s.take());
            if let Some(image) = taken {
                let result = write_ppm(&shot.path, &image);
                if let Ok(mut r) = shot.result.lock() {
                    *r = Some(result);
                }
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
            ui.ctx().request_repaint();
        }
    }
}

fn report(b: &Bench, d: &Session) {
    let frames: Vec<&(f64, f32)> = b.frames.iter().skip(2).collect();
    let mut wall: Vec<f64> = frames.iter().map(|f| f.0).collect();
    let mut cpu: Vec<f64> = frames.iter().map(|f| f.1 as f64).collect();
    let stats = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let n = v.len().max(1);
        let mean = v.iter().sum::<f64>() / n as f64;
        (mean * 1e3, v.get(n / 2).copied().unwrap_or(0.0) * 1e3, v.last().copied().unwrap_or(0.0) * 1e3)
    };
    let (wm, wmed, wmax) = stats(&mut wall);
    let (cm, cmed, cmax) = stats(&mut cpu);
    let load = d.a.as_ref().map_or(0.0, |r| r.load_seconds);
    println!(
        "{{\"steps\": {}, \"frames\": {}, \"load_seconds\": {load:.3}, \"first_frame_seconds\": {:.3}, \"frame_wall_ms\": {{\"mean\": {wm:.2}, \"median\": {wmed:.2}, \"max\": {wmax:.2}}}, \"frame_cpu_ms\": {{\"mean\": {cm:.2}, \"median\": {cmed:.2}, \"max\": {cmax:.2}}}}}",
        d.step_count(),
        frames.len(),
        b.first_frame.unwrap_or(0.0)
    );
}
