//! Reading a trace (format version 1, docs/trace-format.md; written by reference/spec/trace.py).
//!
//! A trace is a zip of `.npy` arrays plus `meta.json`, read through archive.rs within the limits of
//! reference/io/archive.py. Then the schema is validated before any array is used: every field
//! of meta.json the debugger reads has its type, every array its dtype and length, every index
//! the views follow (slots, node ids, children, leaf ranges) its range, and the child links of
//! the binary tree and of the BVH form trees (no node with two parents, no cycle). A corrupt,
//! hostile or foreign trace is refused at the door with one line naming the file and the array,
//! never a panic in a view later.

use std::collections::BTreeMap;
use std::fmt;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

use crate::npy::RawArray;

// The trace format's name, version, array names and collapse states, and the Config: the spec's
// tables (reference/spec/schema/), generated into schema.rs by `make schemas`.
pub use crate::schema::{Config, COLLAPSE_FIELDS, FORMAT, GROW_WARMUP, ITERATION_FIELDS, STATE_INTERIOR, STATE_INVALID, STATE_LEAF, VERSION};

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

impl Config {
    /// The search radius of iteration k, as reference/spec/config.py `Config.radius_at`.
    pub fn radius_at(&self, k: usize) -> usize {
        if self.radius_schedule == "grow" {
            self.radius.min((k as i64 - GROW_WARMUP as i64 + 2).max(1) as usize)
        } else {
            self.radius
        }
    }
}

/// Per binary node, the subtree collapse (reference/spec/collapse.py); only when leaves != "1".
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

/// The final canonical BVH (reference/spec/bvh.py).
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
    /// Arrays this debugger does not draw (a newer writer's), kept so the diff compares them too.
    pub extra: BTreeMap<String, RawArray>,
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
        let file = std::fs::File::open(&path).map_err(|e| fail(format!("cannot read: {e}")))?;
        Self::from_reader(&path, std::io::BufReader::new(file))
    }

    /// Parse a trace held in memory; `path` only names it in messages.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Trace, TraceError> {
        Self::from_reader(path, Cursor::new(bytes))
    }

    /// Parse a trace from any seekable reader (a file is read member by member, not whole).
    pub fn from_reader<R: std::io::Read + std::io::Seek>(path: &Path, r: R) -> Result<Trace, TraceError> {
        let fail = |message: String| TraceError { path: path.to_path_buf(), message };
        let mut archive = crate::archive::read(r, FORMAT, VERSION).map_err(fail)?;
        // Another implementation's trace may hold only some arrays: derive or mark the rest (foreign.rs).
        crate::foreign::fill_absent(&mut archive.meta, &mut archive.arrays).map_err(fail)?;
        Arrays { arrays: archive.arrays, path }.into_trace(archive.meta).map_err(fail)
    }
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
        // The dtype the spec's table declares (schema.rs ARRAYS), before any conversion reads it.
        if let Some(spec) = crate::schema::array(name) {
            if a.descr != spec.dtype {
                return Err(format!("array {name}: dtype is {}, expected {}", a.descr, spec.dtype));
            }
        }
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
        let n = meta.get("primitives").and_then(Value::as_u64).filter(|&n| n >= 1).ok_or("meta.json: primitives is not a positive integer")?;
        crate::archive::MAX_PRIMITIVES.check(n, "meta.json: primitives")?;
        let n = n as usize;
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
        // Interior nodes 0 .. N-2 (ids by the scan, root 0), leaves N-1 .. 2N-2 in Morton order.
        check_tree("nodes", &left, &right, |u| u >= n - 1)?;
        check_permutation("sort/order", &order)?;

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
            in_range("collapse/collapsible", &c.collapsible.iter().map(|&v| v as i32).collect::<Vec<_>>(), 0, 2)?;
            in_range("collapse/primitives", &c.primitives, 1, n as i64 + 1)?;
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
        if b == 0 {
            return Err("array bvh/lo is empty: a BVH has at least its root".into());
        }
        check_tree("bvh", &bvh.left, &bvh.right, |u| bvh.count[u] > 0)?;
        check_permutation("bvh/prims", &bvh.prims)?;
        if let Some(c) = &collapse {
            in_range("collapse/new_id", &c.new_id, -1, b as i64)?;
        }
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

        // What is left are arrays this debugger does not draw: kept, so the diff compares them.
        let extra = std::mem::take(&mut self.arrays);
        Ok(Trace {
            extra,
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

/// The Config of meta.json (schema.rs parse_config), refused as reference/spec/trace.py refuses it.
fn parse_config(v: &Value) -> Result<Config, String> {
    let fields = v.as_object().ok_or_else(|| format!("meta.json: config is {}, not an object", python_repr(v)))?;
    crate::schema::parse_config(fields).map_err(|e| format!("meta.json config: {e}"))
}

// The readers of one Config field by its kind (reference/spec/schema/config.py), for schema.rs:
// a missing field takes its default; a bad value is refused with the table's message, "{value}"
// written as Python's repr writes the value json.load gives it.
fn refusal(message: &str, value: &Value) -> String {
    message.replace("{value}", &python_repr(value))
}

pub fn config_int(v: &Map<String, Value>, key: &str, default: u64, min: u64, max: u64, message: &str) -> Result<u64, String> {
    match v.get(key) {
        None => Ok(default),
        Some(x) => x.as_u64().filter(|n| (min..=max).contains(n)).ok_or_else(|| refusal(message, x)),
    }
}

pub fn config_choice(v: &Map<String, Value>, key: &str, default: u64, choices: &[u64], message: &str) -> Result<u64, String> {
    match v.get(key) {
        None => Ok(default),
        Some(x) => x.as_u64().filter(|n| choices.contains(n)).ok_or_else(|| refusal(message, x)),
    }
}

/// Positive and finite as every execution holds it: in float32 (f64 -> f32 rounds to nearest).
pub fn config_float32(v: &Map<String, Value>, key: &str, default: f64, message: &str) -> Result<f64, String> {
    match v.get(key) {
        None => Ok(default),
        Some(x) => x
            .as_f64()
            .filter(|f| *f > 0.0 && f.is_finite() && (*f as f32) > 0.0 && (*f as f32).is_finite())
            .ok_or_else(|| refusal(message, x)),
    }
}

pub fn config_bool(v: &Map<String, Value>, key: &str, default: bool, message: &str) -> Result<bool, String> {
    match v.get(key) {
        None => Ok(default),
        Some(x) => x.as_bool().ok_or_else(|| refusal(message, x)),
    }
}

pub fn config_enum(v: &Map<String, Value>, key: &str, default: &str, choices: &[&str], message: &str) -> Result<String, String> {
    match v.get(key) {
        None => Ok(default.to_string()),
        Some(Value::String(s)) if choices.contains(&s.as_str()) => Ok(s.clone()),
        Some(x) => Err(refusal(message, x)),
    }
}

/// config.normalise_leaves: str(value).strip().lower() is "adaptive" or decimal digits in [min, max];
/// the canonical spelling ("adaptive" or the size without leading zeros) is kept.
pub fn config_leaves(v: &Map<String, Value>, key: &str, default: &str, min: u64, max: u64, message: &str) -> Result<String, String> {
    let Some(x) = v.get(key) else { return Ok(default.to_string()) };
    let text = match x {
        Value::String(s) => s.trim().to_lowercase(),
        Value::Number(n) if n.is_u64() || n.is_i64() => n.to_string(),
        _ => return Err(refusal(message, x)),
    };
    if text == "adaptive" {
        return Ok(text);
    }
    match text.parse::<u64>() {
        Ok(size) if text.bytes().all(|b| b.is_ascii_digit()) && (min..=max).contains(&size) => Ok(size.to_string()),
        _ => Err(refusal(message, x)),
    }
}

/// Child links that form one tree rooted at node 0, as reference/spec/trace.py check_tree_links
/// states them: `is_leaf` nodes have no children, the others two, each with a larger index than
/// its parent (the ids count down to the root 0, so no cycle); no node is the child of two parents,
/// and every node hangs below the root (a walk up from any node reaches 0).
fn check_tree(name: &str, left: &[i32], right: &[i32], is_leaf: impl Fn(usize) -> bool) -> Result<(), String> {
    let m = left.len();
    let mut parent = vec![-1i64; m];
    for p in 0..m {
        let (l, r) = (left[p], right[p]);
        match (is_leaf(p), l >= 0, r >= 0) {
            (true, false, false) | (false, true, true) => {}
            (true, _, _) => return Err(format!("{name}: leaf {p} has a child ({name}/left[{p}] = {l}, {name}/right[{p}] = {r})")),
            (false, _, _) => return Err(format!("{name}: interior node {p} lacks a child ({name}/left[{p}] = {l}, {name}/right[{p}] = {r})")),
        }
        for (side, c) in [("left", l), ("right", r)] {
            if c < 0 {
                continue;
            }
            if c as usize <= p {
                return Err(format!(
                    "{name}/{side}: node {p} has child {c}, not in ({p}, {m}) (a child index is larger than its parent's; a cycle or an out-of-range link)"
                ));
            }
            let c = c as usize;
            if parent[c] >= 0 {
                return Err(format!("{name}: node {c} is a child of both node {} and node {p}", parent[c]));
            }
            parent[c] = p as i64;
        }
    }
    // 0: not yet known, 1: on the walk in progress, 2: reaches the root.
    let mut state = vec![0u8; m];
    if m > 0 {
        state[0] = 2;
    }
    let mut path = Vec::new();
    for u in 0..m {
        let mut v = u;
        path.clear();
        while state[v] == 0 {
            state[v] = 1;
            path.push(v);
            if parent[v] < 0 {
                return Err(format!("{name}: node {v} is not below the root 0 (no parent)"));
            }
            v = parent[v] as usize;
        }
        if state[v] == 1 {
            return Err(format!("{name}: the child links of node {v} form a cycle"));
        }
        for &w in &path {
            state[w] = 2;
        }
    }
    Ok(())
}

/// Each of 0 .. len-1 exactly once (after in_range has bounded the values).
fn check_permutation(name: &str, values: &[i32]) -> Result<(), String> {
    let mut seen = vec![false; values.len()];
    for (i, &v) in values.iter().enumerate() {
        let slot = usize::try_from(v).ok().and_then(|v| seen.get_mut(v)).ok_or_else(|| format!("{name}[{i}] = {v} is outside 0..{}", values.len() as i64 - 1))?;
        if *slot {
            return Err(format!("{name}[{i}] = {v} appears twice (not a permutation)"));
        }
        *slot = true;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn child_links_are_one_tree() {
        // 0 -> (1, 2), 2 -> (3, 4): a tree; leaves 1, 3, 4.
        let leaf = |u: usize| [1, 3, 4].contains(&u);
        assert_eq!(check_tree("t", &[1, -1, 3, -1, -1], &[2, -1, 4, -1, -1], leaf), Ok(()));
        // A cycle away from the root where every node still has one parent: 3 -> (4, 6), 4 -> (3, 5).
        let leaf = |u: usize| [1, 2, 5, 6].contains(&u);
        let e = check_tree("t", &[1, -1, -1, 4, 3, -1, -1], &[2, -1, -1, 6, 5, -1, -1], leaf).unwrap_err();
        assert_eq!(e, "t/left: node 4 has child 3, not in (4, 7) (a child index is larger than its parent's; a cycle or an out-of-range link)");
        // A node nobody points at.
        let leaf = |u: usize| u >= 1;
        let e = check_tree("t", &[1, -1, -1, -1], &[2, -1, -1, -1], leaf).unwrap_err();
        assert_eq!(e, "t: node 3 is not below the root 0 (no parent)");
        assert_eq!(check_permutation("p", &[2, 0, 1]), Ok(()));
        assert_eq!(check_permutation("p", &[2, 2, 1]), Err("p[1] = 2 appears twice (not a permutation)".into()));
    }
}
