//! Reading a trace (format version 1, docs/trace-format.md; written by reference/trace.py).
//!
//! A trace is a zip of `.npy` arrays plus `meta.json`. This mirrors `reference/archive.py`'s
//! checks (format name, version, each array's dtype and shape against meta) and then checks every
//! index the views follow (slots, node ids, children, leaf ranges), so a corrupt or foreign trace
//! is refused at the door with a message naming the array, instead of panicking in a view later.

use std::collections::BTreeMap;
use std::fmt;
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::npy::{self, RawArray};

pub const FORMAT: &str = "ploc-trace";
pub const VERSION: i64 = 1;
pub const ITERATION_FIELDS: [&str; 5] = ["clusters", "nn", "distance", "new_node", "next_position"];
pub const COLLAPSE_FIELDS: [&str; 8] =
    ["primitives", "area", "cost_leaf", "cost_interior", "cost", "collapsible", "state", "new_id"];
pub const STATE_INVALID: u8 = 0;
pub const STATE_INTERIOR: u8 = 1;
pub const STATE_LEAF: u8 = 2;

/// Why a trace could not be opened: always names the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TraceError {
    pub path: PathBuf,
    pub message: String,
}

impl fmt::Display for TraceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for TraceError {}

/// The build parameters recorded in meta.json (reference/config.py).
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    pub radius: usize,
    pub ties: String,
    pub leaves: String,
    pub morton_bits: u32,
    pub c_t: f64,
    pub c_i: f64,
    /// "fixed": every iteration searches with `radius`; "grow": radius 1 for the first
    /// GROW_WARMUP iterations, then one more per iteration up to `radius`.
    pub radius_schedule: String,
}

/// reference/config.py GROW_WARMUP.
pub const GROW_WARMUP: usize = 3;

impl Config {
    /// The search radius of iteration k, as reference/config.py `Config.radius_at`.
    pub fn radius_at(&self, k: usize) -> usize {
        if self.radius_schedule == "grow" {
            self.radius.min((k as i64 - GROW_WARMUP as i64 + 2).max(1) as usize)
        } else {
            self.radius
        }
    }
}

/// Per binary node, the subtree collapse (reference/collapse.py); only when leaves != "1".
#[derive(Clone, Debug, PartialEq)]
pub struct Collapse {
    pub primitives: Vec<i32>,
    pub area: Vec<f32>,
    pub cost_leaf: Vec<f32>,
    pub cost_interior: Vec<f32>,
    pub cost: Vec<f32>,
    pub collapsible: Vec<u8>,
    pub state: Vec<u8>,
    pub new_id: Vec<i32>,
}

/// The final canonical BVH (reference/bvh.py).
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    pub lo: Vec<[f32; 3]>,
    pub hi: Vec<[f32; 3]>,
    pub left: Vec<i32>,
    pub right: Vec<i32>,
    pub first: Vec<i32>,
    pub count: Vec<i32>,
    pub prims: Vec<i32>,
}

/// One iteration's arrays, each with one entry per slot of the cluster array at its start.
#[derive(Clone, Copy, Debug)]
pub struct Iteration<'a> {
    pub clusters: &'a [i32],
    pub nn: &'a [i32],
    pub distance: &'a [f32],
    pub new_node: &'a [i32],
    pub next_position: &'a [i32],
}

impl Iteration<'_> {
    pub fn len(&self) -> usize {
        self.clusters.len()
    }

    pub fn is_empty(&self) -> bool {
        self.clusters.is_empty()
    }

    /// Slot i is in a mutual pair when nn(nn(i)) == i.
    pub fn is_mutual(&self, i: usize) -> bool {
        let j = self.nn[i] as usize;
        self.nn[j] as usize == i
    }
}

#[derive(Clone, Debug)]
pub struct Trace {
    pub path: PathBuf,
    pub meta: Value,
    pub execution: String,
    pub created_by: String,
    pub digest: String,
    pub config: Config,
    /// N, the primitive count; the binary tree has M = 2N - 1 nodes.
    pub primitives: usize,
    /// E: distances use boxes scaled by 2^-E (the normalised frame).
    pub exponent: i32,
    pub frame_lo: [f32; 3],
    pub frame_hi: [f32; 3],
    pub frame_scale: [f32; 3],
    pub codes: Vec<u64>,
    pub order: Vec<i32>,
    pub node_lo: Vec<[f32; 3]>,
    pub node_hi: Vec<[f32; 3]>,
    pub left: Vec<i32>,
    pub right: Vec<i32>,
    pub offsets: Vec<usize>,
    pub clusters: Vec<i32>,
    pub nn: Vec<i32>,
    pub distance: Vec<f32>,
    pub new_node: Vec<i32>,
    pub next_position: Vec<i32>,
    pub collapse: Option<Collapse>,
    pub bvh: Bvh,
    pub triangles: Option<Vec<[[f32; 3]; 3]>>,
}

impl Trace {
    /// K, the number of PLOC iterations.
    pub fn iterations(&self) -> usize {
        self.offsets.len() - 1
    }

    pub fn node_count(&self) -> usize {
        self.node_lo.len()
    }

    pub fn iteration(&self, k: usize) -> Iteration<'_> {
        let (a, b) = (self.offsets[k], self.offsets[k + 1]);
        Iteration {
            clusters: &self.clusters[a..b],
            nn: &self.nn[a..b],
            distance: &self.distance[a..b],
            new_node: &self.new_node[a..b],
            next_position: &self.next_position[a..b],
        }
    }

    pub fn cluster_count(&self, k: usize) -> usize {
        self.offsets[k + 1] - self.offsets[k]
    }

    /// The node id of a primitive's leaf: the i-th primitive in Morton order is node N-1+i.
    pub fn first_leaf(&self) -> usize {
        self.primitives - 1
    }

    pub fn load(path: impl AsRef<Path>) -> Result<Trace, TraceError> {
        let path = path.as_ref().to_path_buf();
        let fail = |message: String| TraceError { path: path.clone(), message };
        if !path.is_file() {
            return Err(fail(if path.exists() { "not a file".into() } else { "file not found".into() }));
        }
        let bytes = std::fs::read(&path).map_err(|e| fail(format!("cannot read: {e}")))?;
        Self::from_bytes(&path, &bytes)
    }

    /// Parse a trace held in memory; `path` only names it in messages.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Trace, TraceError> {
        let fail = |message: String| TraceError { path: path.to_path_buf(), message };
        let corrupt = |what: String| fail(format!("truncated or corrupt {FORMAT} file ({what})"));
        let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| corrupt(format!("not a readable zip: {e}")))?;
        let meta_bytes = read_entry(&mut zip, "meta.json").map_err(corrupt)?;
        let meta: Value = serde_json::from_slice(&meta_bytes).map_err(|e| corrupt(format!("meta.json: {e}")))?;
        let format = meta.get("format").cloned().unwrap_or(Value::Null);
        if format != Value::String(FORMAT.into()) {
            return Err(fail(format!("not a {FORMAT} file (format is {})", python_repr(&format))));
        }
        match meta.get("version").and_then(Value::as_i64) {
            Some(v) if v <= VERSION => {}
            other => {
                let v = other.map_or_else(|| python_repr(meta.get("version").unwrap_or(&Value::Null)), |v| v.to_string());
                return Err(fail(format!(
                    "{FORMAT} version {v} is newer than this debugger reads (up to {VERSION}); upgrade ploc-lab"
                )));
            }
        }
        let listed = meta.get("arrays").and_then(Value::as_object).ok_or_else(|| corrupt("meta.json has no arrays".into()))?;
        let mut arrays = BTreeMap::new();
        for (name, spec) in listed {
            let (dtype, shape) = parse_spec(spec).ok_or_else(|| corrupt(format!("meta.json: bad entry for array {name}")))?;
            let raw = read_entry(&mut zip, &format!("{name}.npy")).map_err(corrupt)?;
            let array = npy::parse(&raw).map_err(|e| corrupt(format!("{name}.npy: {e}")))?;
            if array.descr != dtype || array.shape != shape {
                return Err(fail(format!(
                    "array {name} is {}{:?}, meta says {dtype}{shape:?}",
                    array.descr, array.shape
                )));
            }
            arrays.insert(name.clone(), array);
        }
        Arrays { arrays, path }.into_trace(meta).map_err(fail)
    }
}

fn read_entry(zip: &mut zip::ZipArchive<Cursor<&[u8]>>, name: &str) -> Result<Vec<u8>, String> {
    let mut entry = zip.by_name(name).map_err(|e| format!("{name}: {e}"))?;
    let mut out = Vec::with_capacity(entry.size().min(1 << 31) as usize);
    entry.read_to_end(&mut out).map_err(|e| format!("{name}: {e}"))?;
    Ok(out)
}

fn parse_spec(spec: &Value) -> Option<(String, Vec<usize>)> {
    let pair = spec.as_array()?;
    let dtype = pair.first()?.as_str()?.to_string();
    let shape = pair.get(1)?.as_array()?.iter().map(|d| d.as_u64().map(|d| d as usize)).collect::<Option<Vec<_>>>()?;
    Some((dtype, shape))
}

/// A JSON value as Python would print it in a message (strings quoted with ').
pub fn python_repr(v: &Value) -> String {
    match v {
        Value::Null => "None".into(),
        Value::Bool(b) => if *b { "True" } else { "False" }.into(),
        Value::String(s) => format!("'{s}'"),
        Value::Array(a) => format!("[{}]", a.iter().map(python_repr).collect::<Vec<_>>().join(", ")),
        Value::Object(o) => {
            let items: Vec<String> = o.iter().map(|(k, v)| format!("'{k}': {}", python_repr(v))).collect();
            format!("{{{}}}", items.join(", "))
        }
        Value::Number(n) => n.to_string(),
    }
}

/// The parsed arrays, taken one by one into the Trace with shape and range checks.
struct Arrays<'p> {
    arrays: BTreeMap<String, RawArray>,
    path: &'p Path,
}

impl Arrays<'_> {
    fn take(&mut self, name: &str, shape: &[Option<usize>]) -> Result<RawArray, String> {
        let a = self.arrays.remove(name).ok_or_else(|| format!("array {name} is missing"))?;
        let fits = a.shape.len() == shape.len() && a.shape.iter().zip(shape).all(|(&d, &want)| want.is_none_or(|w| w == d));
        if !fits {
            let want: Vec<String> = shape.iter().map(|d| d.map_or("*".into(), |d| d.to_string())).collect();
            return Err(format!("array {name} has shape {:?}, expected ({})", a.shape, want.join(", ")));
        }
        Ok(a)
    }

    fn i32s(&mut self, name: &str, len: usize) -> Result<Vec<i32>, String> {
        self.take(name, &[Some(len)])?.to_i32().map_err(|e| format!("array {name}: {e}"))
    }

    fn f32s(&mut self, name: &str, len: usize) -> Result<Vec<f32>, String> {
        self.take(name, &[Some(len)])?.to_f32().map_err(|e| format!("array {name}: {e}"))
    }

    fn u8s(&mut self, name: &str, len: usize) -> Result<Vec<u8>, String> {
        self.take(name, &[Some(len)])?.to_u8().map_err(|e| format!("array {name}: {e}"))
    }

    fn vec3s(&mut self, name: &str, len: Option<usize>) -> Result<Vec<[f32; 3]>, String> {
        self.take(name, &[len, Some(3)])?.to_vec3().map_err(|e| format!("array {name}: {e}"))
    }

    fn three(&mut self, name: &str) -> Result<[f32; 3], String> {
        let v = self.f32s(name, 3)?;
        Ok([v[0], v[1], v[2]])
    }

    fn into_trace(mut self, meta: Value) -> Result<Trace, String> {
        let n = meta.get("primitives").and_then(Value::as_u64).filter(|&n| n >= 1).ok_or("meta.json: primitives is not a positive integer")?
            as usize;
        let m = 2 * n - 1;
        let config = parse_config(meta.get("config").ok_or("meta.json has no config")?)?;
        let text = |key: &str| meta.get(key).and_then(Value::as_str).unwrap_or("").to_string();

        let exponent = self.i32s("frame/exponent", 1)?[0];
        let frame_lo = self.three("morton/frame_lo")?;
        let frame_hi = self.three("morton/frame_hi")?;
        let frame_scale = self.three("morton/frame_scale")?;
        let codes = self.take("morton/codes", &[Some(n)])?.to_u64().map_err(|e| format!("array morton/codes: {e}"))?;
        let order = self.i32s("sort/order", n)?;
        in_range("sort/order", &order, 0, n as i64)?;
        let node_lo = self.vec3s("nodes/lo", Some(m))?;
        let node_hi = self.vec3s("nodes/hi", Some(m))?;
        let left = self.i32s("nodes/left", m)?;
        let right = self.i32s("nodes/right", m)?;
        in_range("nodes/left", &left, -1, m as i64)?;
        in_range("nodes/right", &right, -1, m as i64)?;

        let raw_offsets = self.take("iterations/offsets", &[None])?.to_i64().map_err(|e| format!("array iterations/offsets: {e}"))?;
        if raw_offsets.first() != Some(&0) || raw_offsets.windows(2).any(|w| w[1] < w[0]) {
            return Err("array iterations/offsets must start at 0 and never decrease".into());
        }
        let offsets: Vec<usize> = raw_offsets.iter().map(|&o| o as usize).collect();
        let s = *offsets.last().unwrap_or(&0);
        let k = offsets.len() - 1;
        if meta.get("iterations").and_then(Value::as_u64) != Some(k as u64) {
            return Err(format!("meta.json says {} iterations, iterations/offsets holds {k}", meta.get("iterations").unwrap_or(&Value::Null)));
        }
        let clusters = self.i32s("iterations/clusters", s)?;
        let nn = self.i32s("iterations/nn", s)?;
        let distance = self.f32s("iterations/distance", s)?;
        let new_node = self.i32s("iterations/new_node", s)?;
        let next_position = self.i32s("iterations/next_position", s)?;
        in_range("iterations/clusters", &clusters, 0, m as i64)?;
        in_range("iterations/new_node", &new_node, -1, m as i64)?;
        for it in 0..k {
            let (a, b) = (offsets[it], offsets[it + 1]);
            let next = if it + 1 < k { offsets[it + 2] - offsets[it + 1] } else { 1 };
            let at = |name: &str| format!("{name} of iteration {it}");
            in_range(&at("iterations/nn"), &nn[a..b], 0, (b - a) as i64)?;
            in_range(&at("iterations/next_position"), &next_position[a..b], -1, next as i64)?;
        }

        let collapse = if self.arrays.contains_key("collapse/state") {
            let c = Collapse {
                primitives: self.i32s("collapse/primitives", m)?,
                area: self.f32s("collapse/area", m)?,
                cost_leaf: self.f32s("collapse/cost_leaf", m)?,
                cost_interior: self.f32s("collapse/cost_interior", m)?,
                cost: self.f32s("collapse/cost", m)?,
                collapsible: self.u8s("collapse/collapsible", m)?,
                state: self.u8s("collapse/state", m)?,
                new_id: self.i32s("collapse/new_id", m)?,
            };
            in_range("collapse/state", &c.state.iter().map(|&v| v as i32).collect::<Vec<_>>(), 0, 3)?;
            Some(c)
        } else {
            None
        };

        let bvh_lo = self.vec3s("bvh/lo", None)?;
        let b = bvh_lo.len();
        let bvh = Bvh {
            lo: bvh_lo,
            hi: self.vec3s("bvh/hi", Some(b))?,
            left: self.i32s("bvh/left", b)?,
            right: self.i32s("bvh/right", b)?,
            first: self.i32s("bvh/first", b)?,
            count: self.i32s("bvh/count", b)?,
            prims: self.i32s("bvh/prims", n)?,
        };
        in_range("bvh/left", &bvh.left, -1, b as i64)?;
        in_range("bvh/right", &bvh.right, -1, b as i64)?;
        for (i, (&f, &c)) in bvh.first.iter().zip(&bvh.count).enumerate() {
            if c > 0 && (f < 0 || f as i64 + c as i64 > n as i64) {
                return Err(format!("bvh node {i}: leaf range {f}..{} lies outside bvh/prims", f as i64 + c as i64));
            }
        }

        let triangles = if self.arrays.contains_key("scene/triangles") {
            let a = self.take("scene/triangles", &[Some(n), Some(3), Some(3)])?;
            let flat = a.to_f32().map_err(|e| format!("array scene/triangles: {e}"))?;
            Some(flat.chunks_exact(9).map(|t| [[t[0], t[1], t[2]], [t[3], t[4], t[5]], [t[6], t[7], t[8]]]).collect())
        } else {
            None
        };

        Ok(Trace {
            path: self.path.to_path_buf(),
            execution: text("execution"),
            created_by: text("created_by"),
            digest: text("digest"),
            meta,
            config,
            primitives: n,
            exponent,
            frame_lo,
            frame_hi,
            frame_scale,
            codes,
            order,
            node_lo,
            node_hi,
            left,
            right,
            offsets,
            clusters,
            nn,
            distance,
            new_node,
            next_position,
            collapse,
            bvh,
            triangles,
        })
    }
}

fn in_range(name: &str, values: &[i32], lo: i64, hi: i64) -> Result<(), String> {
    match values.iter().position(|&v| (v as i64) < lo || (v as i64) >= hi) {
        None => Ok(()),
        Some(i) => Err(format!("{name}[{i}] = {} is outside {lo}..{}", values[i], hi - 1)),
    }
}

fn parse_config(v: &Value) -> Result<Config, String> {
    let num = |key: &str| v.get(key).and_then(Value::as_f64).ok_or(format!("meta.json: config.{key} is missing"));
    let text = |key: &str| match v.get(key) {
        Some(Value::String(s)) => Ok(s.clone()),
        Some(Value::Number(n)) => Ok(n.to_string()),
        _ => Err(format!("meta.json: config.{key} is missing")),
    };
    Ok(Config {
        radius: num("radius")? as usize,
        ties: text("ties")?,
        leaves: text("leaves")?,
        morton_bits: num("morton_bits")? as u32,
        c_t: num("c_t")?,
        c_i: num("c_i")?,
        radius_schedule: match v.get("radius_schedule") {
            None => "fixed".into(),
            Some(_) => text("radius_schedule")?,
        },
    })
}
