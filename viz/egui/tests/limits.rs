//! Hostile archives against the reading boundary (archive.rs, the limits of
//! reference/io/archive.py): zip bombs with honest and with lying sizes, members that claim more
//! than they hold, arrays of 1e11 rows, too many members, deep or non-object meta.json, undeclared,
//! duplicated or foreign-compressed members, a compression ratio over the limit, and the limits
//! raised or lowered through their environment variables. Every case is generated here (nothing
//! large is committed), must be refused with one line naming the file and the limit, and must stay
//! within a peak of allocated memory far below what the file claims: a counting allocator measures
//! it. The cases run in one test, one after another, so the peaks and the environment variables
//! they set do not mix with other tests.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{Cursor, Read, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use common::fixture;
use ploc_debugger::trace::Trace;
use zip::CompressionMethod::{Deflated, Stored};
use zip::write::SimpleFileOptions;

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(layout.size(), Ordering::SeqCst) + layout.size();
            PEAK.fetch_max(now, Ordering::SeqCst);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::SeqCst);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

const MB: usize = 1 << 20;
/// What a 100 MB bomb claims, and the bound on what refusing it may allocate.
const BOMB: usize = 100 * MB;
const PEAK_BOUND: usize = 8 * MB;

/// Open `bytes` as a trace; the error, and the most memory allocated on top of what was held before.
fn refuse(bytes: &[u8]) -> (String, usize) {
    let base = CURRENT.load(Ordering::SeqCst);
    PEAK.store(base, Ordering::SeqCst);
    let result = Trace::from_bytes(std::path::Path::new("hostile.trace"), bytes);
    let peak = PEAK.load(Ordering::SeqCst) - base;
    match result {
        Ok(_) => panic!("a hostile trace opened"),
        Err(e) => {
            assert_eq!(e.path, std::path::Path::new("hostile.trace"));
            (e.to_string(), peak)
        }
    }
}

/// The members of the teaching fixture, in archive order.
fn members() -> Vec<(String, Vec<u8>)> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fixture("teaching.trace")).unwrap()).unwrap();
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let name = e.name().unwrap().to_string();
            let mut out = Vec::new();
            e.read_to_end(&mut out).unwrap();
            (name, out)
        })
        .collect()
}

enum Body {
    Bytes(Vec<u8>),
    /// These bytes followed by `n` copies of one byte, streamed into the writer (no big buffer).
    Padded(Vec<u8>, u8, usize),
}

fn zip_of(parts: Vec<(String, Body, zip::CompressionMethod)>) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, body, method) in parts {
        let level = (method == Deflated).then_some(1);
        w.start_file(name, SimpleFileOptions::default().compression_method(method).compression_level(level)).unwrap();
        match body {
            Body::Bytes(b) => w.write_all(&b).unwrap(),
            Body::Padded(head, byte, n) => {
                w.write_all(&head).unwrap();
                std::io::copy(&mut std::io::repeat(byte).take(n as u64), &mut w).unwrap();
            }
        }
    }
    w.finish().unwrap().into_inner()
}

/// The teaching trace with `edit` applied to its member list.
fn edited(edit: impl FnOnce(&mut Vec<(String, Body, zip::CompressionMethod)>)) -> Vec<u8> {
    let mut parts: Vec<_> = members().into_iter().map(|(n, b)| (n, Body::Bytes(b), Deflated)).collect();
    edit(&mut parts);
    zip_of(parts)
}

fn meta_of(parts: &[(String, Body, zip::CompressionMethod)]) -> serde_json::Value {
    match &parts.iter().find(|p| p.0 == "meta.json").unwrap().1 {
        Body::Bytes(b) => serde_json::from_slice(b).unwrap(),
        Body::Padded(..) => unreachable!(),
    }
}

fn set_meta(parts: &mut [(String, Body, zip::CompressionMethod)], meta: &serde_json::Value) {
    parts.iter_mut().find(|p| p.0 == "meta.json").unwrap().1 = Body::Bytes(serde_json::to_vec(meta).unwrap());
}

/// A `.npy` header for `descr` and `shape`, padded as numpy pads it.
fn npy_header(descr: &str, shape: &str, pad_to: usize) -> Vec<u8> {
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while (10 + h.len() + 1) % 64 != 0 || 10 + h.len() + 1 < pad_to {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h.as_bytes());
    out
}

/// Rewrite the uncompressed size recorded for member `name` (local header and central directory).
fn lie_about_size(zip: &mut [u8], name: &str, size: u32) {
    let mut patched = 0;
    for i in 0..zip.len().saturating_sub(46) {
        let (sig, size_at, name_len_at, name_at) = match &zip[i..i + 4] {
            [0x50, 0x4b, 0x03, 0x04] => ("local", 22, 26, 30),
            [0x50, 0x4b, 0x01, 0x02] => ("central", 24, 28, 46),
            _ => continue,
        };
        let len = u16::from_le_bytes([zip[i + name_len_at], zip[i + name_len_at + 1]]) as usize;
        if zip.get(i + name_at..i + name_at + len) == Some(name.as_bytes()) {
            zip[i + size_at..i + size_at + 4].copy_from_slice(&size.to_le_bytes());
            patched += 1;
            let _ = sig;
        }
    }
    assert_eq!(patched, 2, "{name}: local and central headers");
}

fn expect(case: &str, bytes: &[u8], message: &str) {
    expect_one_of(case, bytes, &[message]);
}

/// Refused with one of `messages` (where the zip reader's own check may fire before ours).
fn expect_one_of(case: &str, bytes: &[u8], messages: &[&str]) {
    let started = Instant::now();
    let (e, peak) = refuse(bytes);
    let seconds = started.elapsed().as_secs_f64();
    assert!(e.starts_with("hostile.trace: "), "{case}: {e}");
    assert!(messages.iter().any(|m| e.contains(m)), "{case}: {e}\n  expected one of: {messages:?}");
    assert!(!e.contains('\n'), "{case}: one line: {e}");
    assert!(peak < PEAK_BOUND, "{case}: refusing it allocated {peak} bytes");
    assert!(seconds < 5.0, "{case}: took {seconds:.1} s");
    eprintln!("{case}: refused after allocating {:.2} MB in {seconds:.3} s: {e}", peak as f64 / MB as f64);
}

#[test]
fn hostile_archives_are_refused_within_bounded_memory() {
    // meta.json that inflates to 100 MB (valid JSON: an object then spaces), size declared honestly.
    let meta = serde_json::to_vec(&meta_of(&members().into_iter().map(|(n, b)| (n, Body::Bytes(b), Stored)).collect::<Vec<_>>())).unwrap();
    let bomb = edited(|p| p.iter_mut().find(|m| m.0 == "meta.json").unwrap().1 = Body::Padded(meta.clone(), b' ', BOMB));
    assert!(bomb.len() < 2 * MB, "the bomb is small on disk ({} bytes)", bomb.len());
    expect("meta.json bomb", &bomb, &format!("meta.json size {} ", meta.len() + BOMB));
    expect("meta.json bomb", &bomb, "exceeds the limit of 1048576 bytes (set $PLOC_MAX_META_BYTES to allow more)");

    // The same bomb with its headers claiming 1000 bytes: the zip reader stops at the declared size
    // (and our reader one byte past the limit, whichever comes first).
    let mut liar = bomb.clone();
    lie_about_size(&mut liar, "meta.json", 1000);
    let lying = ["meta.json: File is larger than its declared uncompressed size", "member meta.json inflates past the limit of 1048576 bytes"];
    expect_one_of("meta.json bomb, lying size", &liar, &lying);

    // An array member of 100 MB where meta.json declares 40 int32: refused before inflating.
    let header = npy_header("<i4", "(40,)", 0);
    let big = edited(|p| p.iter_mut().find(|m| m.0 == "sort/order.npy").unwrap().1 = Body::Padded(header.clone(), 0, BOMB));
    expect("array bomb", &big, "member sort/order.npy claims 104857728 bytes for <i4[40] (160 data bytes)");

    // The same with an honest-looking size: the reader stops after the declared 160 data bytes.
    let mut liar = big.clone();
    lie_about_size(&mut liar, "sort/order.npy", (header.len() + 160) as u32);
    expect_one_of("array bomb, lying size", &liar, &["sort/order.npy: File is larger than its declared uncompressed size", "sort/order.npy: longer than its header declares"]);

    // Arrays whose meta.json and .npy header both claim 1e11 rows: nothing is allocated for them.
    let rows = edited(|p| {
        let mut m = meta_of(p);
        m["arrays"]["nodes/lo"] = serde_json::json!(["<f4", [100_000_000_000u64, 3]]);
        set_meta(p, &m);
        p.iter_mut().find(|m| m.0 == "nodes/lo.npy").unwrap().1 = Body::Bytes(npy_header("<f4", "(100000000000, 3)", 0));
    });
    expect("1e11 rows", &rows, "declared array bytes 1200000");
    expect("1e11 rows", &rows, "exceeds the limit of 8589934592 bytes (set $PLOC_MAX_INFLATED_BYTES to allow more)");

    // A .npy header of 20 kB (numpy itself reads at most 10 000 bytes of header).
    let long = edited(|p| p.iter_mut().find(|m| m.0 == "sort/order.npy").unwrap().1 = Body::Padded(npy_header("<i4", "(40,)", 20_000), 0, 160));
    expect("long .npy header", &long, "member sort/order.npy claims");

    // Too many members.
    let crowd = edited(|p| {
        for i in 0..200 {
            p.push((format!("pad/{i}.npy"), Body::Bytes(vec![]), Stored));
        }
    });
    let count = members().len() + 200;
    expect("200 extra members", &crowd, &format!("member count {count} exceeds the limit of 128 members (set $PLOC_MAX_ARCHIVE_MEMBERS to allow more)"));

    // meta.json that is not an object, or nests past the limit.
    for (what, text, message) in [
        ("a list", "[1, 2]".to_string(), "meta.json is a list, not an object"),
        ("null", "null".to_string(), "meta.json is a null, not an object"),
        ("a string", "\"ploc-trace\"".to_string(), "meta.json is a string, not an object"),
        ("300 deep", format!("{}{}", "[".repeat(300), "]".repeat(300)), "meta.json: JSON nesting depth 300 exceeds the limit of 127 levels (set $PLOC_MAX_NESTING_DEPTH"),
        ("128 deep", format!("{{\"a\": {}{}}}", "[".repeat(127), "]".repeat(127)), "meta.json: JSON nesting depth 128 exceeds the limit of 127 levels (set $PLOC_MAX_NESTING_DEPTH"),
        ("not JSON", "{\"format\": ".to_string(), "meta.json: not valid JSON"),
    ] {
        let bytes = edited(|p| p.iter_mut().find(|m| m.0 == "meta.json").unwrap().1 = Body::Bytes(text.into_bytes()));
        expect(&format!("meta.json {what}"), &bytes, message);
    }
    // Raised past what serde_json reads, the limit gives way to the parser's own cap, by name.
    unsafe { std::env::set_var("PLOC_MAX_NESTING_DEPTH", "256") };
    let deep = edited(|p| {
        p.iter_mut().find(|m| m.0 == "meta.json").unwrap().1 = Body::Bytes(format!("{{\"a\": {}{}}}", "[".repeat(199), "]".repeat(199)).into_bytes())
    });
    expect("meta.json 200 deep, limit raised", &deep, "meta.json: JSON nesting depth 200 exceeds the 127 levels");
    unsafe { std::env::remove_var("PLOC_MAX_NESTING_DEPTH") };

    // Members meta.json does not declare, and declared members that are missing.
    let extra = edited(|p| p.push(("extra.npy".into(), Body::Bytes(npy_header("<i4", "(0,)", 0)), Stored)));
    expect("undeclared member", &extra, "member extra.npy is not declared in meta.json");
    let missing = edited(|p| p.retain(|m| m.0 != "bvh/prims.npy"));
    expect("missing member", &missing, "member bvh/prims.npy declared in meta.json is missing");

    // A dtype an archive never holds, and a declared shape that is not a list of sizes.
    let pickled = edited(|p| {
        let mut m = meta_of(p);
        m["arrays"]["sort/order"] = serde_json::json!(["|O", [40]]);
        set_meta(p, &m);
    });
    expect("object dtype", &pickled, "array sort/order has dtype \"|O\"; an archive holds only");
    let shapeless = edited(|p| {
        let mut m = meta_of(p);
        m["arrays"]["sort/order"] = serde_json::json!(["<i4", [-40]]);
        set_meta(p, &m);
    });
    expect("negative shape", &shapeless, "array sort/order has a bad shape [-40]");

    // Two members of one name (the second name patched in place).
    let mut twins = edited(|p| p.push(("zzzz/order.npy".into(), Body::Bytes(vec![1, 2, 3]), Stored)));
    let (from, to) = (b"zzzz/order.npy".as_slice(), b"sort/order.npy".as_slice());
    for i in 0..twins.len() - from.len() {
        if &twins[i..i + from.len()] == from {
            twins[i..i + from.len()].copy_from_slice(to);
        }
    }
    expect("duplicate member", &twins, "appears twice");

    // A compression method other than stored and deflated (method 12, bzip2, patched in).
    let mut bz = edited(|_| {});
    for i in 0..bz.len() - 46 {
        if bz[i..i + 4] == [0x50, 0x4b, 0x01, 0x02] && &bz[i + 46..i + 55] == b"meta.json" {
            bz[i + 10..i + 12].copy_from_slice(&12u16.to_le_bytes());
        }
    }
    expect("bzip2 member", &bz, "member meta.json uses zip compression");

    // The ratio limit, lowered through its variable, on a 2 MB member of zeros.
    let zeros = edited(|p| {
        let mut m = meta_of(p);
        m["arrays"]["extra/zeros"] = serde_json::json!(["|u1", [2 * MB]]);
        set_meta(p, &m);
        p.push(("extra/zeros.npy".into(), Body::Padded(npy_header("|u1", &format!("({},)", 2 * MB), 0), 0, 2 * MB), Deflated));
    });
    // SAFETY: this test is the only one in its binary; nothing else reads the environment meanwhile.
    unsafe { std::env::set_var("PLOC_MAX_RATIO", "50") };
    expect("ratio", &zeros, "member extra/zeros.npy: compression ratio");
    expect("ratio", &zeros, "exceeds the limit of 50 to 1 (set $PLOC_MAX_RATIO to allow more)");
    unsafe { std::env::remove_var("PLOC_MAX_RATIO") };
    // Within the default ratio the same archive opens, and its extra array is kept for the diff.
    let t = Trace::from_bytes(std::path::Path::new("zeros.trace"), &zeros).unwrap();
    assert_eq!(t.extra["extra/zeros"].data.len(), 2 * MB);

    // Every limit is settable: a lower meta.json limit refuses the plain fixture, naming it.
    let plain = std::fs::read(fixture("teaching.trace")).unwrap();
    unsafe { std::env::set_var("PLOC_MAX_META_BYTES", "100") };
    expect("lowered meta limit", &plain, "(set $PLOC_MAX_META_BYTES to allow more)");
    unsafe { std::env::set_var("PLOC_MAX_META_BYTES", "lots") };
    expect("bad limit value", &plain, "$PLOC_MAX_META_BYTES=\"lots\" is not a positive integer");
    unsafe { std::env::remove_var("PLOC_MAX_META_BYTES") };
    unsafe { std::env::set_var("PLOC_MAX_PRIMITIVES", "39") };
    expect("lowered primitive limit", &plain, "meta.json: primitives 40 exceeds the limit of 39 primitives (set $PLOC_MAX_PRIMITIVES");
    unsafe { std::env::remove_var("PLOC_MAX_PRIMITIVES") };
    Trace::from_bytes(std::path::Path::new("plain.trace"), &plain).expect("the fixture opens within the default limits");
}
