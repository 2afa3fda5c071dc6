//! Traces from other implementations, which may hold only some of the format's arrays.
//!
//! The views need every array, so before the schema is validated (trace.rs) the absent ones are
//! derived where the rules of PLOC determine them, and otherwise filled with a placeholder the
//! views show as absent (meta.json gains an `absent` list naming them all):
//!
//!   derived     iterations/clusters, new_node, next_position from nn (the mutual pairs merge into
//!               the lower slot, ids by the format's scan, the compaction keeps the order); bvh/*
//!               as the binary tree with one primitive per leaf; meta.json iterations and config
//!   placeholder frame/exponent 0 (distances in the input's coordinates), the Morton frame and
//!               codes 0, iterations/distance NaN
//!
//! What cannot be derived must be there: sort/order, nodes/*, iterations/offsets and nn (the
//! least a run can be stepped through with). `ploc verify` says what a partial trace satisfies.

use std::collections::BTreeMap;

use serde_json::{json, Value};

use crate::npy::RawArray;
use crate::schema::{Presence, ARRAYS};

/// The arrays a trace must hold for the debugger to step through it.
pub const REQUIRED: [&str; 7] = ["sort/order", "nodes/lo", "nodes/hi", "nodes/left", "nodes/right", "iterations/offsets", "iterations/nn"];

fn raw<T: Copy>(descr: &str, shape: Vec<usize>, values: &[T], bytes: fn(T) -> Vec<u8>) -> RawArray {
    RawArray { descr: descr.into(), shape, data: values.iter().flat_map(|&v| bytes(v)).collect() }
}

fn i32s(shape: Vec<usize>, v: &[i32]) -> RawArray {
    raw("<i4", shape, v, |x| x.to_le_bytes().to_vec())
}

fn f32s(shape: Vec<usize>, v: &[f32]) -> RawArray {
    raw("<f4", shape, v, |x| x.to_le_bytes().to_vec())
}

/// The names of the arrays that were absent from the file (meta.json `absent`, set by `fill_absent`).
pub fn absent(meta: &Value) -> Vec<String> {
    meta.get("absent").and_then(Value::as_array).map_or_else(Vec::new, |a| a.iter().filter_map(|v| v.as_str().map(String::from)).collect())
}

/// Derive or fill every array of the format the trace lacks; an error names what cannot be.
pub fn fill_absent(meta: &mut Value, arrays: &mut BTreeMap<String, RawArray>) -> Result<(), String> {
    let missing: Vec<&str> = ARRAYS.iter().filter(|a| a.presence == Presence::Always && !arrays.contains_key(a.name)).map(|a| a.name).collect();
    if missing.is_empty() && meta.get("config").is_some() {
        return Ok(());
    }
    if let Some(need) = REQUIRED.iter().find(|n| !arrays.contains_key(**n)) {
        return Err(format!("array {need} is missing (a trace needs at least {} to be stepped through; `ploc verify` checks what it holds)", REQUIRED.join(", ")));
    }
    let n = meta.get("primitives").and_then(Value::as_u64).filter(|&n| n >= 1).ok_or("meta.json: primitives is not a positive integer")? as usize;
    crate::archive::MAX_PRIMITIVES.check(n as u64, "meta.json: primitives")?;
    let m = 2 * n - 1;
    let get = |name: &str| arrays.get(name).ok_or_else(|| format!("array {name} is missing"));
    let offsets = get("iterations/offsets")?.to_i64().map_err(|e| format!("array iterations/offsets: {e}"))?;
    let nn = get("iterations/nn")?.to_i32().map_err(|e| format!("array iterations/nn: {e}"))?;
    if offsets.first() != Some(&0) || offsets.windows(2).any(|w| w[1] < w[0]) || *offsets.last().unwrap_or(&0) as usize != nn.len() {
        return Err("array iterations/offsets must start at 0, never decrease and end at the length of iterations/nn".into());
    }
    let k = offsets.len() - 1;
    let s = nn.len();
    let mut filled = Vec::new();
    let mut put = |arrays: &mut BTreeMap<String, RawArray>, name: &str, a: RawArray| {
        if !arrays.contains_key(name) {
            arrays.insert(name.into(), a);
            filled.push(name.to_string());
        }
    };
    put(arrays, "frame/exponent", i32s(vec![1], &[0]));
    for name in ["morton/frame_lo", "morton/frame_hi", "morton/frame_scale"] {
        put(arrays, name, f32s(vec![3], &[0.0; 3]));
    }
    put(arrays, "morton/codes", raw("<u8", vec![n], &vec![0u64; n], |x| x.to_le_bytes().to_vec()));
    put(arrays, "iterations/distance", f32s(vec![s], &vec![f32::NAN; s]));
    let derive = ["iterations/clusters", "iterations/new_node", "iterations/next_position"].iter().any(|a| !arrays.contains_key(*a));
    if derive {
        let (clusters, new_node, next_position) = rebuild(n, &offsets, &nn)?;
        put(arrays, "iterations/clusters", i32s(vec![s], &clusters));
        put(arrays, "iterations/new_node", i32s(vec![s], &new_node));
        put(arrays, "iterations/next_position", i32s(vec![s], &next_position));
    }
    if !arrays.contains_key("bvh/lo") {
        let left = get_i32(arrays, "nodes/left")?;
        let first: Vec<i32> = (0..m).map(|v| if left.get(v).is_some_and(|&l| l < 0) { (v + 1 - n) as i32 } else { -1 }).collect();
        let count: Vec<i32> = (0..m).map(|v| i32::from(left.get(v).is_some_and(|&l| l < 0))).collect();
        for (to, from) in [("bvh/lo", "nodes/lo"), ("bvh/hi", "nodes/hi"), ("bvh/left", "nodes/left"), ("bvh/right", "nodes/right"), ("bvh/prims", "sort/order")] {
            let copy = arrays[from].clone();
            put(arrays, to, copy);
        }
        put(arrays, "bvh/first", i32s(vec![m], &first));
        put(arrays, "bvh/count", i32s(vec![m], &count));
    }
    let object = meta.as_object_mut().ok_or("meta.json is not an object")?;
    if !object.contains_key("config") {
        object.insert("config".into(), json!({}));
        filled.push("meta.json config".into());
    }
    object.entry("iterations").or_insert(json!(k));
    object.insert("absent".into(), json!(filled));
    Ok(())
}

fn get_i32(arrays: &BTreeMap<String, RawArray>, name: &str) -> Result<Vec<i32>, String> {
    arrays.get(name).ok_or_else(|| format!("array {name} is missing"))?.to_i32().map_err(|e| format!("array {name}: {e}"))
}

/// The cluster arrays the recorded nn make by PLOC's rules: per iteration (clusters, new_node, next_position).
fn rebuild(n: usize, offsets: &[i64], nn: &[i32]) -> Result<(Vec<i32>, Vec<i32>, Vec<i32>), String> {
    let (mut all_clusters, mut all_new, mut all_next) = (Vec::new(), Vec::new(), Vec::new());
    let mut clusters: Vec<i32> = (n - 1..2 * n - 1).map(|v| v as i32).collect();
    let mut next_free = n as i64 - 1;
    for k in 0..offsets.len() - 1 {
        let (a, b) = (offsets[k] as usize, offsets[k + 1] as usize);
        let c = b - a;
        if clusters.len() != c {
            return Err(format!("iteration {k} holds {c} entries, the merges rebuilt from iterations/nn leave {}", clusters.len()));
        }
        let near = &nn[a..b];
        if let Some(i) = near.iter().position(|&j| j < 0 || j as usize >= c) {
            return Err(format!("iterations/nn of iteration {k}: slot {i} has nn {}, outside 0..{}", near[i], c - 1));
        }
        let mutual = |i: usize| near[near[i] as usize] as usize == i;
        let merges = (0..c).filter(|&i| mutual(i) && i < near[i] as usize).count() as i64;
        let mut id = next_free - merges;
        if id < 0 {
            return Err(format!("iteration {k}: more merges than interior nodes"));
        }
        let mut following = Vec::with_capacity(c);
        for i in 0..c {
            let pair = mutual(i);
            all_clusters.push(clusters[i]);
            if pair && i > near[i] as usize {
                all_new.push(-1);
                all_next.push(-1);
                continue;
            }
            all_next.push(following.len() as i32);
            if pair {
                all_new.push(id as i32);
                following.push(id as i32);
                id += 1;
            } else {
                all_new.push(-1);
                following.push(clusters[i]);
            }
        }
        next_free -= merges;
        clusters = following;
    }
    Ok((all_clusters, all_new, all_next))
}
