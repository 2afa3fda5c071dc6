//! A missing, truncated, corrupt, foreign or newer-version trace gives a clear error naming the
//! file and what is wrong, never a panic (issue: "Errors"); the window shows the same message.

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};

use common::{fixture, poke_i32, rewrite, rewrite_meta, temp_dir};
use ploc_debugger::app::Debugger;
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
    assert!(e.contains("array sort/order is <i4[40], meta says <i4[3]"), "{e}");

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
    assert!(e.contains("truncated or corrupt ploc-trace file (iterations/clusters.npy"), "{e}");
}

#[test]
fn the_window_shows_the_error_instead_of_panicking() {
    let dir = temp_dir("window");
    let d = Debugger::open(&dir.join("absent.trace"), None);
    assert!(d.a.is_none());
    assert_eq!(d.errors.len(), 1);
    assert!(d.errors[0].ends_with("absent.trace: file not found"));
    // B failing also keeps the window on the message.
    let d = Debugger::open(&fixture("teaching.trace"), Some(&dir.join("absent-b.trace")));
    assert!(d.a.is_none() && d.errors[0].contains("absent-b.trace"));
}
