//! The first divergence between two traces, mirroring reference/compare.py check for check.
//!
//! The walk follows the pipeline, so the first difference is the earliest cause: the input
//! (config, primitive count), the normalised frame and Morton codes, the sort, the leaf boxes,
//! then per iteration the cluster array, the search (nn, distance), the merges (new_node, then the
//! new nodes' children and boxes) and the compaction, then the iteration count, the collapse and
//! the final BVH. Then every array of the trace is compared whole, by its name in the archive, so
//! what the walk does not look at (the children of leaves, the boxes of nodes no merge names, the
//! iteration offsets, the scene's triangles, arrays a newer writer added) is never reported
//! "identical" when it differs: step `arrays`, the field the array's name, the index its first
//! differing row. Floats compare bit for bit. The message is the one `ploc compare` prints (Python
//! reprs included), which the Python tests check on tampered traces.

use serde_json::Value;

use crate::steps::{Phase, Step, index_of, steps};
use crate::trace::{Trace, python_repr};

/// A value at the divergence, printed as Python prints it.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    Int(i64),
    Float(f64),
    Bool(bool),
    Text(String),
    List(Vec<Val>),
    Json(Value),
}

impl Val {
    pub fn repr(&self) -> String {
        match self {
            Val::Int(v) => v.to_string(),
            Val::Float(v) => py_float(*v),
            Val::Bool(b) => if *b { "True" } else { "False" }.into(),
            Val::Text(s) => format!("'{s}'"),
            Val::List(items) => format!("[{}]", items.iter().map(Val::repr).collect::<Vec<_>>().join(", ")),
            Val::Json(v) => python_repr(v),
        }
    }

    /// JSON as Python's json.dumps writes it (non-finite floats as Infinity / NaN).
    pub fn to_json(&self) -> String {
        match self {
            Val::Int(v) => v.to_string(),
            Val::Float(v) if v.is_nan() => "NaN".into(),
            Val::Float(v) if v.is_infinite() => if *v > 0.0 { "Infinity" } else { "-Infinity" }.into(),
            Val::Float(v) => py_float(*v),
            Val::Bool(b) => b.to_string(),
            Val::Text(s) => Value::String(s.clone()).to_string(),
            Val::List(items) => format!("[{}]", items.iter().map(Val::to_json).collect::<Vec<_>>().join(", ")),
            Val::Json(v) => v.to_string(),
        }
    }
}

/// Python's repr of a float: the shortest round-trip digits, fixed notation for exponents -4..16.
pub fn py_float(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    let sci = format!("{v:e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let negative = mantissa.starts_with('-');
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let sign = if negative { "-" } else { "" };
    if (-4..16).contains(&exp) {
        let point = exp + 1; // digits before the decimal point
        let body = if point <= 0 {
            format!("0.{}{}", "0".repeat((-point) as usize), digits)
        } else if point as usize >= digits.len() {
            format!("{}{}.0", digits, "0".repeat(point as usize - digits.len()))
        } else {
            format!("{}.{}", &digits[..point as usize], &digits[point as usize..])
        };
        format!("{sign}{body}")
    } else {
        let m = if digits.len() > 1 { format!("{}.{}", &digits[..1], &digits[1..]) } else { digits };
        format!("{sign}{m}e{}{:02}", if exp < 0 { '-' } else { '+' }, exp.abs())
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    pub step: String,
    pub field: String,
    pub index: Option<i64>,
    pub iteration: Option<usize>,
    pub a: Val,
    pub b: Val,
    pub what: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut where_ = vec![format!("step {}", self.step)];
        if let Some(k) = self.iteration {
            where_.insert(0, format!("iteration {k}"));
        }
        if let Some(i) = self.index {
            where_.push(format!("{} {i}", self.what));
        }
        write!(f, "first divergence at {}: {} is {} in A, {} in B", where_.join(", "), self.field, self.a.repr(), self.b.repr())
    }
}

impl Divergence {
    /// The debugger step to show for this divergence, as an index into trace A's steps.
    pub fn step_index(&self, a: &Trace) -> usize {
        let k = a.iterations();
        let last = steps(k, a.collapse.is_some()).len() - 1;
        let at = |phase, it: usize| if it < k { index_of(Step { phase, iteration: Some(it) }, k) } else { last };
        let it = self.iteration.unwrap_or(0);
        match self.step.as_str() {
            "input" | "morton" => 0,
            "sort" | "boxes" => 1,
            "clusters" | "search" => at(Phase::NearestNeighbours, it),
            "merge" => at(Phase::MutualMerges, it),
            "compaction" => at(Phase::Compaction, it),
            // One run stopped after `it` iterations: show the last compaction both have.
            "iterations" if it > 0 => at(Phase::Compaction, it - 1),
            "iterations" => 1,
            _ => last,
        }
    }

    pub fn to_json(&self) -> String {
        let opt = |v: Option<i64>| v.map_or("null".to_string(), |v| v.to_string());
        format!(
            "{{\"a\": {}, \"b\": {}, \"field\": {}, \"index\": {}, \"iteration\": {}, \"message\": {}, \"step\": {}, \"what\": {}}}",
            self.a.to_json(),
            self.b.to_json(),
            Value::String(self.field.clone()),
            opt(self.index),
            opt(self.iteration.map(|k| k as i64)),
            Value::String(self.to_string()),
            Value::String(self.step.clone()),
            Value::String(self.what.clone()),
        )
    }
}

/// Rows that compare bit for bit and print as Python's `.tolist()` / `.item()` would.
trait Row: Copy {
    fn bits(self) -> u128;
    fn val(self) -> Val;
}

impl Row for i32 {
    fn bits(self) -> u128 {
        self as u32 as u128
    }
    fn val(self) -> Val {
        Val::Int(self as i64)
    }
}

impl Row for u8 {
    fn bits(self) -> u128 {
        self as u128
    }
    fn val(self) -> Val {
        Val::Int(self as i64)
    }
}

impl Row for usize {
    fn bits(self) -> u128 {
        self as u128
    }
    fn val(self) -> Val {
        Val::Int(self as i64)
    }
}

impl Row for u64 {
    fn bits(self) -> u128 {
        self as u128
    }
    fn val(self) -> Val {
        Val::Int(self as i64)
    }
}

impl Row for f32 {
    fn bits(self) -> u128 {
        self.to_bits() as u128
    }
    fn val(self) -> Val {
        Val::Float(self as f64)
    }
}

impl Row for [f32; 3] {
    fn bits(self) -> u128 {
        (self[0].to_bits() as u128) | ((self[1].to_bits() as u128) << 32) | ((self[2].to_bits() as u128) << 64)
    }
    fn val(self) -> Val {
        Val::List(self.iter().map(|&v| Val::Float(v as f64)).collect())
    }
}

/// compare._first_difference: the first differing row, or the shorter length if only lengths differ.
fn first_difference<T: Row>(a: &[T], b: &[T]) -> Option<usize> {
    let n = a.len().min(b.len());
    if let Some(i) = (0..n).find(|&i| a[i].bits() != b[i].bits()) {
        return Some(i);
    }
    (a.len() != b.len()).then_some(n)
}

fn check<T: Row>(step: &str, field: &str, a: &[T], b: &[T], what: &str, iteration: Option<usize>, index_map: Option<&[usize]>) -> Option<Divergence> {
    let i = first_difference(a, b)?;
    let missing = || Val::Text("<missing>".into());
    Some(Divergence {
        step: step.into(),
        field: field.into(),
        index: Some(index_map.and_then(|m| m.get(i).copied()).unwrap_or(i) as i64),
        iteration,
        a: a.get(i).map_or_else(missing, |v| v.val()),
        b: b.get(i).map_or_else(missing, |v| v.val()),
        what: what.into(),
    })
}

fn whole(step: &str, field: &str, iteration: Option<usize>, a: Val, b: Val) -> Divergence {
    Divergence { step: step.into(), field: field.into(), index: None, iteration, a, b, what: "cluster".into() }
}

fn gather<T: Copy>(values: &[T], ids: &[usize]) -> Vec<T> {
    ids.iter().filter_map(|&i| values.get(i).copied()).collect()
}

/// None when the two traces record the same run bit for bit; else the first divergence.
pub fn first_divergence(a: &Trace, b: &Trace) -> Option<Divergence> {
    for key in ["config", "primitives"] {
        let (va, vb) = (a.meta.get(key).cloned().unwrap_or(Value::Null), b.meta.get(key).cloned().unwrap_or(Value::Null));
        if va != vb {
            return Some(whole("input", key, None, Val::Json(va), Val::Json(vb)));
        }
    }
    let d = check("morton", "frame/exponent", &[a.exponent], &[b.exponent], "axis", None, None)
        .or_else(|| check("morton", "morton/frame_lo", &a.frame_lo, &b.frame_lo, "axis", None, None))
        .or_else(|| check("morton", "morton/frame_hi", &a.frame_hi, &b.frame_hi, "axis", None, None))
        .or_else(|| check("morton", "morton/frame_scale", &a.frame_scale, &b.frame_scale, "axis", None, None))
        .or_else(|| check("morton", "code", &a.codes, &b.codes, "primitive", None, None))
        .or_else(|| check("sort", "order", &a.order, &b.order, "position", None, None))
        .or_else(|| {
            let leaves = a.first_leaf()..a.node_count();
            check("boxes", "leaf lo", &a.node_lo[leaves.clone()], &b.node_lo[leaves.clone()], "position", None, None)
                .or_else(|| check("boxes", "leaf hi", &a.node_hi[leaves.clone()], &b.node_hi[leaves], "position", None, None))
        });
    if d.is_some() {
        return d;
    }
    for k in 0..a.iterations().min(b.iterations()) {
        // A trace built in memory (the tests, a tool) may hold offsets its arrays do not: the walk
        // stops there and the whole-array pass below names the offsets.
        if !sound(a, k) || !sound(b, k) {
            return every_array(a, b);
        }
        let (ia, ib) = (a.iteration(k), b.iteration(k));
        let it = Some(k);
        let d = check("clusters", "clusters", ia.clusters, ib.clusters, "cluster", it, None)
            .or_else(|| check("search", "nn", ia.nn, ib.nn, "cluster", it, None))
            .or_else(|| check("search", "distance", ia.distance, ib.distance, "cluster", it, None))
            .or_else(|| check("merge", "new_node", ia.new_node, ib.new_node, "cluster", it, None))
            .or_else(|| {
                let slots: Vec<usize> = (0..ia.len()).filter(|&i| ia.new_node[i] >= 0).collect();
                let ids: Vec<usize> = slots.iter().map(|&i| ia.new_node[i] as usize).collect();
                let s = Some(slots.as_slice());
                check("merge", "node left", &gather(&a.left, &ids), &gather(&b.left, &ids), "cluster", it, s)
                    .or_else(|| check("merge", "node right", &gather(&a.right, &ids), &gather(&b.right, &ids), "cluster", it, s))
                    .or_else(|| check("merge", "node lo", &gather(&a.node_lo, &ids), &gather(&b.node_lo, &ids), "cluster", it, s))
                    .or_else(|| check("merge", "node hi", &gather(&a.node_hi, &ids), &gather(&b.node_hi, &ids), "cluster", it, s))
            })
            .or_else(|| check("compaction", "next_position", ia.next_position, ib.next_position, "cluster", it, None));
        if d.is_some() {
            return d;
        }
    }
    if a.iterations() != b.iterations() {
        let k = Some(a.iterations().min(b.iterations()));
        return Some(whole("iterations", "count", k, Val::Int(a.iterations() as i64), Val::Int(b.iterations() as i64)));
    }
    match (&a.collapse, &b.collapse) {
        (Some(_), None) | (None, Some(_)) => {
            return Some(whole("collapse", "present", None, Val::Bool(a.collapse.is_some()), Val::Bool(b.collapse.is_some())));
        }
        (Some(ca), Some(cb)) => {
            let d = check("collapse", "primitives", &ca.primitives, &cb.primitives, "node", None, None)
                .or_else(|| check("collapse", "area", &ca.area, &cb.area, "node", None, None))
                .or_else(|| check("collapse", "cost_leaf", &ca.cost_leaf, &cb.cost_leaf, "node", None, None))
                .or_else(|| check("collapse", "cost_interior", &ca.cost_interior, &cb.cost_interior, "node", None, None))
                .or_else(|| check("collapse", "cost", &ca.cost, &cb.cost, "node", None, None))
                .or_else(|| check("collapse", "collapsible", &ca.collapsible, &cb.collapsible, "node", None, None))
                .or_else(|| check("collapse", "state", &ca.state, &cb.state, "node", None, None))
                .or_else(|| check("collapse", "new_id", &ca.new_id, &cb.new_id, "node", None, None));
            if d.is_some() {
                return d;
            }
        }
        (None, None) => {}
    }
    let (x, y) = (&a.bvh, &b.bvh);
    check("bvh", "lo", &x.lo, &y.lo, "node", None, None)
        .or_else(|| check("bvh", "hi", &x.hi, &y.hi, "node", None, None))
        .or_else(|| check("bvh", "left", &x.left, &y.left, "node", None, None))
        .or_else(|| check("bvh", "right", &x.right, &y.right, "node", None, None))
        .or_else(|| check("bvh", "first", &x.first, &y.first, "node", None, None))
        .or_else(|| check("bvh", "count", &x.count, &y.count, "node", None, None))
        .or_else(|| check("bvh", "prims", &x.prims, &y.prims, "prims entry", None, None))
        .or_else(|| every_array(a, b))
}

/// Whether iteration k's slice of the iteration arrays lies inside them.
fn sound(t: &Trace, k: usize) -> bool {
    let (lo, hi) = (t.offsets[k], t.offsets[k + 1]);
    let n = [t.clusters.len(), t.nn.len(), t.distance.len(), t.new_node.len(), t.next_position.len()];
    lo <= hi && n.iter().all(|&len| hi <= len)
}

/// The names of every array a trace holds, in the order of the archive's sorted member names.
pub fn array_names(t: &Trace) -> Vec<String> {
    let mut names: Vec<String> = [
        "frame/exponent",
        "morton/frame_lo",
        "morton/frame_hi",
        "morton/frame_scale",
        "morton/codes",
        "sort/order",
        "nodes/lo",
        "nodes/hi",
        "nodes/left",
        "nodes/right",
        "iterations/offsets",
        "iterations/clusters",
        "iterations/nn",
        "iterations/distance",
        "iterations/new_node",
        "iterations/next_position",
        "bvh/lo",
        "bvh/hi",
        "bvh/left",
        "bvh/right",
        "bvh/first",
        "bvh/count",
        "bvh/prims",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if t.collapse.is_some() {
        names.extend(crate::trace::COLLAPSE_FIELDS.iter().map(|f| format!("collapse/{f}")));
    }
    if t.triangles.is_some() {
        names.push("scene/triangles".into());
    }
    names.extend(t.extra.keys().cloned());
    names.sort();
    names
}

/// One array of a trace by name, as comparable rows (None when the trace lacks it).
fn rows(t: &Trace, name: &str) -> Option<Vec<u128>> {
    fn bits<T: Row>(v: &[T]) -> Vec<u128> {
        v.iter().map(|&x| x.bits()).collect()
    }
    let c = t.collapse.as_ref();
    Some(match name {
        "frame/exponent" => bits(&[t.exponent]),
        "morton/frame_lo" => bits(&t.frame_lo),
        "morton/frame_hi" => bits(&t.frame_hi),
        "morton/frame_scale" => bits(&t.frame_scale),
        "morton/codes" => bits(&t.codes),
        "sort/order" => bits(&t.order),
        "nodes/lo" => bits(&t.node_lo),
        "nodes/hi" => bits(&t.node_hi),
        "nodes/left" => bits(&t.left),
        "nodes/right" => bits(&t.right),
        "iterations/offsets" => bits(&t.offsets),
        "iterations/clusters" => bits(&t.clusters),
        "iterations/nn" => bits(&t.nn),
        "iterations/distance" => bits(&t.distance),
        "iterations/new_node" => bits(&t.new_node),
        "iterations/next_position" => bits(&t.next_position),
        "bvh/lo" => bits(&t.bvh.lo),
        "bvh/hi" => bits(&t.bvh.hi),
        "bvh/left" => bits(&t.bvh.left),
        "bvh/right" => bits(&t.bvh.right),
        "bvh/first" => bits(&t.bvh.first),
        "bvh/count" => bits(&t.bvh.count),
        "bvh/prims" => bits(&t.bvh.prims),
        "collapse/primitives" => bits(&c?.primitives),
        "collapse/area" => bits(&c?.area),
        "collapse/cost_leaf" => bits(&c?.cost_leaf),
        "collapse/cost_interior" => bits(&c?.cost_interior),
        "collapse/cost" => bits(&c?.cost),
        "collapse/collapsible" => bits(&c?.collapsible),
        "collapse/state" => bits(&c?.state),
        "collapse/new_id" => bits(&c?.new_id),
        "scene/triangles" => t.triangles.as_ref()?.iter().flat_map(|tri| tri.iter().map(|&p| p.bits())).collect(),
        other => {
            // An array this debugger does not draw: its elements' bytes (dtype and shape are
            // compared before, in every_array).
            let raw = t.extra.get(other)?;
            let item = crate::npy::item_size(&raw.descr).unwrap_or(1);
            raw.data.chunks(item).map(|c| c.iter().rev().fold(0u128, |h, &b| (h << 8) | b as u128)).collect()
        }
    })
}

/// After the walk: the first array, by name, that differs anywhere (or that one trace lacks).
fn every_array(a: &Trace, b: &Trace) -> Option<Divergence> {
    let mut names = array_names(a);
    names.extend(array_names(b));
    names.sort();
    names.dedup();
    for name in names {
        let (xa, xb) = (a.extra.get(&name), b.extra.get(&name));
        if let (Some(x), Some(y)) = (xa, xb) {
            if x.descr != y.descr || x.shape != y.shape {
                let kind = |r: &crate::npy::RawArray| Val::Text(format!("{}{:?}", r.descr, r.shape));
                return Some(Divergence { step: "arrays".into(), field: name.clone(), index: None, iteration: None, a: kind(x), b: kind(y), what: "row".into() });
            }
        }
        let (ra, rb) = (rows(a, &name), rows(b, &name));
        let differs = match (&ra, &rb) {
            (Some(x), Some(y)) => first_difference_bits(x, y),
            _ => Some(0),
        };
        if let Some(i) = differs {
            let at = |t: &Trace, r: &Option<Vec<u128>>| match r {
                None => Val::Text("<missing array>".into()),
                Some(r) if i < r.len() => element(t, &name, i),
                Some(_) => Val::Text("<missing>".into()),
            };
            return Some(Divergence { step: "arrays".into(), field: name.clone(), index: Some(i as i64), iteration: None, a: at(a, &ra), b: at(b, &rb), what: "row".into() });
        }
    }
    None
}

fn first_difference_bits(a: &[u128], b: &[u128]) -> Option<usize> {
    let n = a.len().min(b.len());
    (0..n).find(|&i| a[i] != b[i]).or((a.len() != b.len()).then_some(n))
}

/// Row i of array `name` as Python prints it (an element, or a row of three for boxes).
fn element(t: &Trace, name: &str, i: usize) -> Val {
    let c = t.collapse.as_ref();
    let get = |v: Option<Val>| v.unwrap_or(Val::Text("<missing>".into()));
    get(match name {
        "frame/exponent" => Some(Val::Int(t.exponent as i64)),
        "morton/frame_lo" => t.frame_lo.get(i).map(|v| v.val()),
        "morton/frame_hi" => t.frame_hi.get(i).map(|v| v.val()),
        "morton/frame_scale" => t.frame_scale.get(i).map(|v| v.val()),
        "morton/codes" => t.codes.get(i).map(|v| v.val()),
        "sort/order" => t.order.get(i).map(|v| v.val()),
        "nodes/lo" => t.node_lo.get(i).map(|v| v.val()),
        "nodes/hi" => t.node_hi.get(i).map(|v| v.val()),
        "nodes/left" => t.left.get(i).map(|v| v.val()),
        "nodes/right" => t.right.get(i).map(|v| v.val()),
        "iterations/offsets" => t.offsets.get(i).map(|v| v.val()),
        "iterations/clusters" => t.clusters.get(i).map(|v| v.val()),
        "iterations/nn" => t.nn.get(i).map(|v| v.val()),
        "iterations/distance" => t.distance.get(i).map(|v| v.val()),
        "iterations/new_node" => t.new_node.get(i).map(|v| v.val()),
        "iterations/next_position" => t.next_position.get(i).map(|v| v.val()),
        "bvh/lo" => t.bvh.lo.get(i).map(|v| v.val()),
        "bvh/hi" => t.bvh.hi.get(i).map(|v| v.val()),
        "bvh/left" => t.bvh.left.get(i).map(|v| v.val()),
        "bvh/right" => t.bvh.right.get(i).map(|v| v.val()),
        "bvh/first" => t.bvh.first.get(i).map(|v| v.val()),
        "bvh/count" => t.bvh.count.get(i).map(|v| v.val()),
        "bvh/prims" => t.bvh.prims.get(i).map(|v| v.val()),
        "collapse/primitives" => c.and_then(|c| c.primitives.get(i)).map(|v| v.val()),
        "collapse/area" => c.and_then(|c| c.area.get(i)).map(|v| v.val()),
        "collapse/cost_leaf" => c.and_then(|c| c.cost_leaf.get(i)).map(|v| v.val()),
        "collapse/cost_interior" => c.and_then(|c| c.cost_interior.get(i)).map(|v| v.val()),
        "collapse/cost" => c.and_then(|c| c.cost.get(i)).map(|v| v.val()),
        "collapse/collapsible" => c.and_then(|c| c.collapsible.get(i)).map(|v| v.val()),
        "collapse/state" => c.and_then(|c| c.state.get(i)).map(|v| v.val()),
        "collapse/new_id" => c.and_then(|c| c.new_id.get(i)).map(|v| v.val()),
        "scene/triangles" => t.triangles.as_ref().and_then(|tr| tr.get(i / 3)).map(|tri| tri[i % 3].val()),
        _ => t.extra.get(name).and_then(|raw| raw_element(raw, i)),
    })
}

/// Element i of an array the debugger does not draw, decoded by its dtype.
fn raw_element(raw: &crate::npy::RawArray, i: usize) -> Option<Val> {
    let item = crate::npy::item_size(&raw.descr)?;
    let b = raw.data.get(i * item..(i + 1) * item)?;
    let mut w = [0u8; 8];
    w[..item].copy_from_slice(b);
    let (kind, signed) = (raw.descr.as_bytes().get(1).copied(), i64::from_le_bytes(w) << (64 - 8 * item) >> (64 - 8 * item));
    Some(match (kind, item) {
        (Some(b'f'), 4) => Val::Float(f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64),
        (Some(b'f'), 8) => Val::Float(f64::from_le_bytes(w)),
        (Some(b'i'), _) => Val::Int(signed),
        (Some(b'b'), _) => Val::Bool(b[0] != 0),
        _ => Val::Int(u64::from_le_bytes(w) as i64),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_print_as_python_repr() {
        for (v, s) in [
            (2.0, "2.0"),
            (0.1f32 as f64, "0.10000000149011612"),
            (1e-5, "1e-05"),
            (1.5e-7, "1.5e-07"),
            (123456.0, "123456.0"),
            (1e16, "1e+16"),
            (1.25e17, "1.25e+17"),
            (0.0001, "0.0001"),
            (-3.5, "-3.5"),
            (0.0, "0.0"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(py_float(v), s, "{v}");
        }
    }

    #[test]
    fn first_difference_follows_compare_py() {
        assert_eq!(first_difference(&[1, 2, 3], &[1, 2, 3]), None);
        assert_eq!(first_difference(&[1, 2, 3], &[1, 5, 3]), Some(1));
        assert_eq!(first_difference(&[1, 2], &[1, 2, 3]), Some(2));
        // -0.0 and 0.0 differ bit for bit, as in the reference.
        assert_eq!(first_difference(&[0.0f32], &[-0.0f32]), Some(0));
        let d = check("search", "nn", &[1, 2], &[1, 2, 3], "cluster", Some(4), None).unwrap();
        assert_eq!(d.to_string(), "first divergence at iteration 4, step search, cluster 2: nn is '<missing>' in A, 3 in B");
    }
}
