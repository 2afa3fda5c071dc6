//! A missing, truncated, corrupt, foreign, newer-version or schema-breaking trace gives a clear
//! one-line error naming the file and what is wrong, never a panic (the contract of
//! docs/trace-format.md and the reading boundary of docs/design.md); the window shows the same
//! message. Hostile sizes and the limits are tests/limits.rs.

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};

use common::{fixture, poke_i32, rewrite, rewrite_meta, temp_dir};
use ploc_debugger::session::Session;
use ploc_debugger::diff::first_divergence;
use ploc_debugger::trace::Trace;

fn error_of(path: &std::path::Path) -> String {
    match Trace::load(path) {
        Ok(_) => panic!("{} opened, but should not", path.display()),
        Err(e) => {
            assert_eq!(e.path, path, "the error names the file");
            e.to_string()
        }
    }
}

#[test]
fn missing_file() {
    let dir = temp_dir("missing");
    let e = error_of(&dir.join("nothing.trace"));
    assert!(e.ends_with("nothing.trace: file not found"), "{e}");
    assert!(error_of(&dir).ends_with(": not a file"));
}

#[test]
fn truncated_file() {
    let bytes = std::fs::read(fixture("teaching.trace")).unwrap();
    let dir = temp_dir("truncated");
    for cut in [0, 10, bytes.len() / 3, bytes.len() / 2, bytes.len() - 30] {
        let p = dir.join(format!("cut{cut}.trace"));
        std::fs::write(&p, &bytes[..cut]).unwrap();
        let e = error_of(&p);
        assert!(e.contains("truncated or corrupt ploc-trace file"), "{e}");
    }
}

#[test]
fn corrupt_bytes_never_panic() {
    let bytes = std::fs::read(fixture("teaching.trace")).unwrap();
    let original = Trace::load(fixture("teaching.trace")).unwrap();
    let dir = temp_dir("corrupt");
    let mut refused = 0;
    for k in 0..97 {
        let at = k * bytes.len() / 97;
        let mut bad = bytes.clone();
        bad[at] ^= 0x5a;
        let p = dir.join("bad.trace");
        std::fs::write(&p, &bad).unwrap();
        let outcome = catch_unwind(AssertUnwindSafe(|| Trace::load(&p))).unwrap_or_else(|_| panic!("panicked on a flipped byte at {at}"));
        match outcome {
            Err(e) => {
                refused += 1;
                assert!(!e.message.is_empty());
            }
            // A flip in a header field nobody reads (a timestamp, say) may pass: then the
            // trace must read exactly as the original.
            Ok(t) => assert_eq!(first_divergence(&original, &t), None, "a flip at {at} changed the trace silently"),
        }
    }
    // CRC-32 checks catch every flip inside an entry's data.
    assert!(refused > 60, "only {refused} of 97 corruptions were refused");
    let p = dir.join("garbage.trace");
    std::fs::write(&p, b"this is not a zip file at all").unwrap();
    assert!(error_of(&p).contains("not a readable zip"));
}

#[test]
fn newer_version_is_refused_with_upgrade_advice() {
    let dir = temp_dir("newer");
    let p = dir.join("v2.trace");
    rewrite_meta(&fixture("teaching.trace"), &p, |m| m["version"] = 2.into());
    let e = error_of(&p);
    assert!(e.ends_with("ploc-trace version 2 is newer than this debugger reads (up to 1); upgrade ploc-lab"), "{e}");
}

#[test]
fn foreign_or_inconsistent_archives() {
    let dir = temp_dir("foreign");
    let src = fixture("teaching.trace");
    let p = dir.join("bvh.trace");
    rewrite_meta(&src, &p, |m| m["format"] = "ploc-bvh".into());
    assert!(error_of(&p).ends_with("not a ploc-trace file (format is 'ploc-bvh')"));

    rewrite_meta(&src, &p, |m| m["arrays"]["sort/order"][1] = serde_json::json!([3]));
    let e = error_of(&p);
    assert!(e.contains("member sort/order.npy: the .npy header says <i4[40], meta.json says <i4[3]"), "{e}");
    // A member too short for what meta.json declares is refused before it is inflated.
    rewrite_meta(&src, &p, |m| m["arrays"]["sort/order"][1] = serde_json::json!([4000]));
    let e = error_of(&p);
    assert!(e.contains("member sort/order.npy claims 288 bytes for <i4[4000] (16000 data bytes)"), "{e}");

    rewrite(&src, &p, |name, _| (name == "meta.json").then(|| b"{not json".to_vec()));
    assert!(error_of(&p).contains("meta.json"));

    // A slot index out of range would crash a view later: refused at the door, named.
    rewrite(&src, &p, |name, bytes| (name == "iterations/nn.npy").then(|| poke_i32(bytes, 3, 999)));
    let e = error_of(&p);
    assert!(e.contains("iterations/nn of iteration 0[3] = 999 is outside 0..39"), "{e}");

    rewrite(&src, &p, |name, bytes| (name == "nodes/left.npy").then(|| poke_i32(bytes, 0, 100_000)));
    assert!(error_of(&p).contains("nodes/left[0] = 100000 is outside -1..78"));

    let entries_without = |skip: &'static str| {
        let q = dir.join("without.trace");
        let mut zin = zip::ZipArchive::new(std::fs::File::open(&src).unwrap()).unwrap();
        let mut zout = zip::ZipWriter::new(std::fs::File::create(&q).unwrap());
        for i in 0..zin.len() {
            let name = zin.by_index(i).unwrap().name().unwrap().to_string();
            if name != skip {
                zout.raw_copy_file(zin.by_index(i).unwrap()).unwrap();
            }
        }
        zout.finish().unwrap();
        q
    };
    let e = error_of(&entries_without("iterations/clusters.npy"));
    assert!(e.contains("truncated or corrupt ploc-trace file (member iterations/clusters.npy declared in meta.json is missing)"), "{e}");
}

#[test]
fn the_window_shows_the_error_instead_of_panicking() {
    let dir = temp_dir("window");
    let d = Session::open(&dir.join("absent.trace"), None);
    assert!(d.a.is_none());
    assert_eq!(d.errors.len(), 1);
    assert!(d.errors[0].ends_with("absent.trace: file not found"));
    // B failing also keeps the window on the message.
    let d = Session::open(&fixture("teaching.trace"), Some(&dir.join("absent-b.trace")));
    assert!(d.a.is_none() && d.errors[0].contains("absent-b.trace"));
}

/// The teaching fixture with one int32 of one array replaced.
fn poked(dir: &std::path::Path, array: &str, index: usize, value: i32) -> std::path::PathBuf {
    let p = dir.join(format!("{}-{index}.trace", array.replace('/', "-")));
    let member = format!("{array}.npy");
    rewrite(&fixture("teaching.trace"), &p, |name, bytes| (name == member).then(|| poke_i32(bytes, index, value)));
    p
}

#[test]
fn child_links_must_form_one_tree() {
    // teaching: 40 primitives, interior nodes 0 .. 38, leaves 39 .. 78.
    let dir = temp_dir("tree");
    let t = Trace::load(fixture("teaching.trace")).unwrap();
    let e = error_of(&poked(&dir, "nodes/left", 5, 0));
    assert!(e.ends_with("nodes/left: node 5 has child 0, not in (5, 79) (a child index is larger than its parent's; a cycle or an out-of-range link)"), "{e}");
    // Node 5 takes node 7's left child as its own: that child now has two parents.
    let e = error_of(&poked(&dir, "nodes/left", 5, t.left[7]));
    assert!(e.contains(&format!("nodes: node {} is a child of both node 5 and node 7", t.left[7])) || e.contains("is a child of both"), "{e}");
    let e = error_of(&poked(&dir, "nodes/right", 45, 3));
    assert!(e.ends_with("nodes: leaf 45 has a child (nodes/left[45] = -1, nodes/right[45] = 3)"), "{e}");
    let e = error_of(&poked(&dir, "nodes/right", 2, -1));
    assert!(e.contains("nodes: interior node 2 lacks a child"), "{e}");
    let e = error_of(&poked(&dir, "bvh/left", 0, 0));
    assert!(e.contains("bvh/left: node 0 has child 0, not in (0, 45)"), "{e}");
    let e = error_of(&poked(&dir, "sort/order", 1, t.order[0]));
    assert!(e.ends_with(&format!("sort/order[1] = {} appears twice (not a permutation)", t.order[0])), "{e}");
    let e = error_of(&poked(&dir, "bvh/prims", 3, 40));
    assert!(e.ends_with("bvh/prims[3] = 40 is outside 0..39"), "{e}");
}

#[test]
fn meta_fields_are_typed() {
    let dir = temp_dir("meta");
    let src = fixture("teaching.trace");
    let p = dir.join("m.trace");
    let cases: Vec<(Box<dyn Fn(&mut serde_json::Value)>, &str)> = vec![
        (Box::new(|m| m["version"] = true.into()), "ploc-trace version True is not a positive integer"),
        (Box::new(|m| m["version"] = 1.5.into()), "ploc-trace version 1.5 is not a positive integer"),
        (Box::new(|m| m["primitives"] = "40".into()), "meta.json: primitives is not a positive integer"),
        (Box::new(|m| m["primitives"] = serde_json::json!(10_000_000_000u64)), "meta.json: primitives 10000000000 exceeds the limit of 50000000 primitives"),
        (Box::new(|m| m["config"] = serde_json::json!([])), "meta.json: config is [], not an object"),
        (Box::new(|m| m["config"]["radius"] = "14".into()), "meta.json config: radius must be an integer >= 1 and <= 2147483647, got '14'"),
        (Box::new(|m| m["config"]["radius"] = 0.into()), "meta.json config: radius must be an integer >= 1 and <= 2147483647, got 0"),
        (Box::new(|m| m["config"]["morton_bits"] = 31.into()), "meta.json config: morton_bits must be 30 or 63, got 31"),
        (Box::new(|m| m["config"]["ties"] = "random".into()), "meta.json config: ties must be one of robust, paper, got 'random'"),
        (Box::new(|m| m["config"]["morton_axes"] = 3.into()), "meta.json config: morton_axes must be one of all, nonflat, got 3"),
        (Box::new(|m| m["config"]["morton_extended"] = "yes".into()), "meta.json config: morton_extended must be true or false, got 'yes'"),
        (Box::new(|m| m["config"]["c_t"] = (-3.0).into()), "meta.json config: c_t must be a positive finite number, got -3.0"),
        (Box::new(|m| m["config"]["leaves"] = 0.into()), "meta.json config: leaves must be 1, 'adaptive' or a maximum leaf size >= 1 and <= 2147483647, got 0"),
        (Box::new(|m| m["config"]["knob"] = 1.into()), "meta.json config: unknown config fields: knob"),
        (Box::new(|m| m["iterations"] = 3.into()), "meta.json says 3 iterations, iterations/offsets holds 9"),
    ];
    for (edit, message) in cases {
        rewrite_meta(&src, &p, &*edit);
        let e = error_of(&p);
        assert!(e.contains(message), "{e}\n  expected: {message}");
    }
    // The Config reads with Python's field names and values.
    let t = Trace::load(&src).unwrap();
    assert_eq!((t.config.radius_schedule.as_str(), t.config.morton_extended, t.config.morton_axes.as_str()), ("fixed", false, "all"));
}
