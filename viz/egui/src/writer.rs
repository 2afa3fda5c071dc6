//! Write a trace (docs/trace-format.md) from a Rust implementation of PLOC: std only, beside the
//! debugger's reader, checked against the same generated table (schema.rs `ARRAYS`, from
//! reference/spec/schema/trace.py).
//!
//! ```no_run
//! use ploc_debugger::writer::TraceWriter;
//! let mut w = TraceWriter::create("mine.trace", 4).unwrap();
//! w.meta_str("execution", "my-ploc");
//! w.meta_raw("choices", r#"{"distance": "float64", "frame": "input", "morton": "own"}"#);
//! w.array("sort/order", &[0i32, 1, 2, 3], &[4]).unwrap();
//! w.iteration(4, None, Some(&[1, 0, 3, 2]), None, None, None).unwrap();
//! w.finish().unwrap();  // written to mine.trace.tmp, renamed into place
//! ```
//!
//! A stored (uncompressed) zip of `.npy` members and meta.json. Whole arrays go from the caller's
//! slice to the file; the per-iteration arrays are kept (once, little-endian) until `finish`,
//! which writes them, iterations/offsets and meta.json. Archives up to 4 GiB (no zip64).

use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::schema::ARRAYS;

/// A number type the format stores, with its numpy descr.
pub trait Element: Copy {
    const DESCR: &'static str;
    fn put(self, out: &mut Vec<u8>);
}

macro_rules! element {
    ($t:ty, $d:expr) => {
        impl Element for $t {
            const DESCR: &'static str = $d;
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    };
}
element!(i32, "<i4");
element!(i64, "<i8");
element!(u64, "<u8");
element!(f32, "<f4");
element!(u8, "|u1");

struct Member {
    name: String,
    offset: u64,
    size: u64,
    crc: u32,
}

pub struct TraceWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    at: u64,
    members: Vec<Member>,
    listing: Vec<String>,
    meta: Vec<(String, String)>,
    offsets: Vec<i64>,
    iterations: Option<[Option<Vec<u8>>; 5]>,
}

const ITERATION_ARRAYS: [&str; 5] = ["iterations/clusters", "iterations/nn", "iterations/distance", "iterations/new_node", "iterations/next_position"];

fn crc32(mut crc: u32, data: &[u8]) -> u32 {
    crc = !crc;
    for &b in data {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { 0xEDB8_8320 ^ (crc >> 1) } else { crc >> 1 };
        }
    }
    !crc
}

fn json_string(s: &str) -> String {
    serde_json::Value::String(s.to_string()).to_string()
}

fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims = match shape {
        [d] => format!("{d},"),
        _ => shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", "),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({dims}), }}");
    while (10 + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

impl TraceWriter {
    pub fn create(path: impl AsRef<Path>, primitives: usize) -> Result<TraceWriter, String> {
        if primitives < 1 {
            return Err("a trace needs at least one primitive".into());
        }
        let path = path.as_ref().to_path_buf();
        let tmp = PathBuf::from(format!("{}.tmp", path.display()));
        let file = File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
        let mut w = TraceWriter { path, tmp, out: Some(BufWriter::new(file)), at: 0, members: Vec::new(), listing: Vec::new(),
                                  meta: Vec::new(), offsets: vec![0], iterations: None };
        w.meta_str("format", "ploc-trace");
        w.meta_raw("version", "1");
        w.meta_str("created_by", "ploc_debugger::writer");
        w.meta_str("execution", "foreign");
        w.meta_str("digest", "");
        w.meta_raw("primitives", &primitives.to_string());
        Ok(w)
    }

    pub fn meta_str(&mut self, key: &str, value: &str) {
        self.meta_raw(key, &json_string(value));
    }

    /// A meta.json entry as JSON text (an object such as config or choices).
    pub fn meta_raw(&mut self, key: &str, json: &str) {
        match self.meta.iter_mut().find(|(k, _)| k == key) {
            Some(entry) => entry.1 = json.to_string(),
            None => self.meta.push((key.to_string(), json.to_string())),
        }
    }

    /// One whole array of the format; its dtype is checked against the table.
    pub fn array<T: Element>(&mut self, name: &str, data: &[T], shape: &[usize]) -> Result<(), String> {
        let spec = ARRAYS.iter().find(|a| a.name == name).ok_or_else(|| format!("{name} is not an array of the trace format"))?;
        if spec.dtype != T::DESCR {
            return Err(format!("{name} is {}, not {}", spec.dtype, T::DESCR));
        }
        if shape.iter().product::<usize>() != data.len() || shape.len() != spec.shape.len() {
            return Err(format!("{name}: shape {shape:?} does not fit {} values of a {}-dimensional array", data.len(), spec.shape.len()));
        }
        if self.listing.iter().any(|l| l.starts_with(&format!("{}:", json_string(name)))) {
            return Err(format!("{name} is written twice"));
        }
        let mut bytes = npy_header(T::DESCR, shape);
        bytes.reserve(data.len() * std::mem::size_of::<T>());
        for &v in data {
            v.put(&mut bytes);
        }
        self.member(&format!("{name}.npy"), &bytes)?;
        let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
        self.listing.push(format!("{}: [\"{}\", [{}]]", json_string(name), T::DESCR, dims.join(", ")));
        Ok(())
    }

    /// One PLOC iteration of `count` clusters; None: that array is not recorded (the same in every iteration).
    pub fn iteration(&mut self, count: usize, clusters: Option<&[i32]>, nn: Option<&[i32]>, distance: Option<&[f32]>,
                     new_node: Option<&[i32]>, next_position: Option<&[i32]>) -> Result<(), String> {
        let given = [clusters.is_some(), nn.is_some(), distance.is_some(), new_node.is_some(), next_position.is_some()];
        let spools = self.iterations.get_or_insert_with(|| given.map(|g| g.then(Vec::new)));
        for (f, g) in given.iter().enumerate() {
            if *g != spools[f].is_some() {
                return Err(format!("{} is recorded in some iterations only", ITERATION_ARRAYS[f]));
            }
        }
        let ints = [clusters, nn, None, new_node, next_position];
        for (f, values) in ints.iter().enumerate() {
            if let (Some(v), Some(out)) = (values, spools[f].as_mut()) {
                if v.len() != count {
                    return Err(format!("{}: {} values for {count} clusters", ITERATION_ARRAYS[f], v.len()));
                }
                v.iter().for_each(|&x| x.put(out));
            }
        }
        if let (Some(v), Some(out)) = (distance, spools[2].as_mut()) {
            if v.len() != count {
                return Err(format!("iterations/distance: {} values for {count} clusters", v.len()));
            }
            v.iter().for_each(|&x| x.put(out));
        }
        self.offsets.push(self.offsets[self.offsets.len() - 1] + count as i64);
        Ok(())
    }

    /// Write the iterations, offsets and meta.json, close the zip and rename it into place.
    pub fn finish(mut self) -> Result<(), String> {
        let s = self.offsets[self.offsets.len() - 1] as usize;
        if let Some(spools) = self.iterations.take() {
            for (f, spool) in spools.into_iter().enumerate() {
                if let Some(bytes) = spool {
                    let descr = if f == 2 { "<f4" } else { "<i4" };
                    let mut member = npy_header(descr, &[s]);
                    member.extend_from_slice(&bytes);
                    self.member(&format!("{}.npy", ITERATION_ARRAYS[f]), &member)?;
                    self.listing.push(format!("{}: [\"{descr}\", [{s}]]", json_string(ITERATION_ARRAYS[f])));
                }
            }
        }
        let offsets = self.offsets.clone();
        self.array("iterations/offsets", &offsets, &[offsets.len()])?;
        self.meta_raw("iterations", &(offsets.len() - 1).to_string());
        let listing = format!("{{{}}}", self.listing.join(", "));
        self.meta_raw("arrays", &listing);
        let body: Vec<String> = self.meta.iter().map(|(k, v)| format!("{}: {v}", json_string(k))).collect();
        let meta = format!("{{\n {}\n}}\n", body.join(",\n "));
        serde_json::from_str::<serde_json::Value>(&meta).map_err(|e| format!("meta.json is not valid JSON ({e}): check meta_raw's text"))?;
        self.member("meta.json", meta.as_bytes())?;
        self.central_directory()?;
        let out = self.out.take().ok_or("already finished")?;
        out.into_inner().map_err(|e| e.to_string())?.sync_all().map_err(|e| e.to_string())?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| format!("{}: {e}", self.path.display()))
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), String> {
        let out = self.out.as_mut().ok_or("already finished")?;
        out.write_all(bytes).map_err(|e| format!("{}: {e}", self.tmp.display()))?;
        self.at += bytes.len() as u64;
        Ok(())
    }

    fn member(&mut self, name: &str, data: &[u8]) -> Result<(), String> {
        if data.len() as u64 >= 0xFFFF_FFFF || self.at >= 0xFFFF_FFFF {
            return Err(format!("{name}: the archive exceeds 4 GiB (this writer writes no zip64)"));
        }
        let crc = crc32(0, data);
        let mut h = Vec::with_capacity(30 + name.len());
        h.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        for v in [20u16, 0, 0, 0, 0x21] {
            h.extend_from_slice(&v.to_le_bytes());
        }
        for v in [crc, data.len() as u32, data.len() as u32] {
            h.extend_from_slice(&v.to_le_bytes());
        }
        h.extend_from_slice(&(name.len() as u16).to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes());
        h.extend_from_slice(name.as_bytes());
        let offset = self.at;
        self.write(&h)?;
        self.write(data)?;
        self.members.push(Member { name: name.to_string(), offset, size: data.len() as u64, crc });
        Ok(())
    }

    fn central_directory(&mut self) -> Result<(), String> {
        let start = self.at;
        let mut d = Vec::new();
        for m in &self.members {
            d.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
            for v in [20u16, 20, 0, 0, 0, 0x21] {
                d.extend_from_slice(&v.to_le_bytes());
            }
            for v in [m.crc, m.size as u32, m.size as u32] {
                d.extend_from_slice(&v.to_le_bytes());
            }
            for v in [m.name.len() as u16, 0, 0, 0, 0] {
                d.extend_from_slice(&v.to_le_bytes());
            }
            d.extend_from_slice(&0u32.to_le_bytes());
            d.extend_from_slice(&(m.offset as u32).to_le_bytes());
            d.extend_from_slice(m.name.as_bytes());
        }
        let count = self.members.len() as u16;
        d.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        for v in [0u16, 0, count, count] {
            d.extend_from_slice(&v.to_le_bytes());
        }
        d.extend_from_slice(&(d.len() as u32 - 12).to_le_bytes());
        d.extend_from_slice(&(start as u32).to_le_bytes());
        d.extend_from_slice(&0u16.to_le_bytes());
        self.write(&d)?;
        let _ = self.out.as_mut().map(|o| o.seek(SeekFrom::End(0)));
        Ok(())
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);  // not finished: no half-written trace is left
        }
    }
}
