//! Shared by the integration tests: where the fixture traces are, and how to make broken ones.
//!
//! The fixtures are written by the Python reference in the same `make test` run
//! (viz/egui/build.mk: `ploc trace ... -o build/egui-fixtures/NAME.trace`); PLOC_EGUI_FIXTURES
//! overrides the folder. A missing fixture fails the test with the command that makes it.

#![allow(dead_code)]

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use ploc_debugger::trace::Trace;

pub fn fixtures_dir() -> PathBuf {
    match std::env::var_os("PLOC_EGUI_FIXTURES") {
        Some(dir) => PathBuf::from(dir),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../build/egui-fixtures"),
    }
}

pub fn fixture(name: &str) -> PathBuf {
    let p = fixtures_dir().join(name);
    assert!(
        p.is_file(),
        "fixture trace {} is missing: run `make -f Makefile egui-fixtures` from the repository root (or `make test`)",
        p.display()
    );
    p
}

pub fn load(name: &str) -> Trace {
    Trace::load(fixture(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh temporary folder under the target dir, unique per test.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Copy the zip at `src` to `dst`, letting `edit` replace (Some) or keep (None) each entry.
pub fn rewrite(src: &Path, dst: &Path, mut edit: impl FnMut(&str, &[u8]) -> Option<Vec<u8>>) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for i in 0..zin.len() {
        let mut entry = zin.by_index(i).unwrap();
        let name = entry.name().unwrap().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        let bytes = edit(&name, &bytes).unwrap_or(bytes);
        zout.start_file(name, options).unwrap();
        zout.write_all(&bytes).unwrap();
    }
    zout.finish().unwrap();
}

/// Edit meta.json as JSON.
pub fn rewrite_meta(src: &Path, dst: &Path, edit: impl Fn(&mut serde_json::Value)) {
    rewrite(src, dst, |name, bytes| {
        (name == "meta.json").then(|| {
            let mut meta: serde_json::Value = serde_json::from_slice(bytes).unwrap();
            edit(&mut meta);
            serde_json::to_vec(&meta).unwrap()
        })
    });
}

/// Overwrite one little-endian int32 of an `.npy` entry (index counted in elements).
pub fn poke_i32(npy: &[u8], index: usize, value: i32) -> Vec<u8> {
    let header = 10 + u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let mut out = npy.to_vec();
    out[header + 4 * index..header + 4 * index + 4].copy_from_slice(&value.to_le_bytes());
    out
}
