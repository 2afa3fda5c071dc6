//! The first divergence between two traces, mirroring reference/spec/compare.py check for check.
//!
//! The walk follows the pipeline, so the first difference is the earliest cause: the input
//! (config, primitive count), the normalised frame and Morton codes, the sort, the leaf boxes,
//! then per iteration the cluster array, the search (nn, distance), the merges (new_node, then the
//! new nodes' children and boxes) and the compaction, then the iteration count, the collapse and
//! the final BVH. Then, as compare.py does, every array of the two traces is compared whole by its
//! name in the archive (presence, dtype and row shape, then the first differing row), so what the
//! walk does not visit (the children of leaves, the offsets, the scene's triangles, an array a newer
//! writer added) is never reported "identical" when it differs; then every meta entry but the
//! writer's name. Each divergence names the trace array and row it was found in. Floats compare bit
//! for bit. The message is the one `ploc compare` prints (Python reprs included), which the Python
//! tests check on tampered traces.

use serde_json::Value;

mod whole;

pub use whole::array_names;
use whole::{every_array, every_meta};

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
    /// The trace array (or `meta/KEY`) holding the first difference, and its row there.
    pub array: Option<String>,
    pub element: Option<i64>,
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
    /// Where the difference sits in the file: `nodes/left[12]`, or `meta/digest` (compare.py's
    /// `Divergence.location`).
    pub fn location(&self) -> String {
        match (&self.array, self.element) {
            (None, _) => String::new(),
            (Some(a), None) => a.clone(),
            (Some(a), Some(e)) => format!("{a}[{e}]"),
        }
    }

    /// The debugger step to show for this divergence, as an index into trace A's steps.
    pub fn step_index(&self, a: &Trace) -> usize {
        let k = a.iterations();
        let last = steps(k, a.collapse.is_some()).len() - 1;
        let at = |phase, it: usize| if it < k { index_of(Step { phase, iteration: Some(it) }, k) } else { last };
        let it = self.iteration.unwrap_or(0);
        match self.step.as_str() {
            "input" | "boxes" | "morton_codes" => 0,
            "sort" => 1,
            // A whole-array difference has no iteration: show the last step.
            "nearest_neighbours" | "mutual_merges" | "compaction" if self.iteration.is_none() => last,
            "nearest_neighbours" => at(Phase::NearestNeighbours, it),
            "mutual_merges" => at(Phase::MutualMerges, it),
            // A count that differs after the last iteration both have: `at` shows the last step.
            "compaction" => at(Phase::Compaction, it),
            _ => last,
        }
    }

    pub fn to_json(&self) -> String {
        let opt = |v: Option<i64>| v.map_or("null".to_string(), |v| v.to_string());
        format!(
            "{{\"a\": {}, \"array\": {}, \"b\": {}, \"element\": {}, \"field\": {}, \"index\": {}, \"iteration\": {}, \"message\": {}, \"step\": {}, \"what\": {}}}",
            self.a.to_json(),
            self.array.as_ref().map_or("null".to_string(), |a| Value::String(a.clone()).to_string()),
            self.b.to_json(),
            opt(self.element),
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

/// Where the rows a check compares sit in their trace array (compare._check's `rows`).
#[derive(Clone, Copy)]
enum Rows<'a> {
    /// Row i is element i.
    Same,
    /// Row i is element base + i (one iteration's slice).
    From(usize),
    /// Row i is element ids[i] (the new nodes of a merge).
    Ids(&'a [usize]),
}

impl Rows<'_> {
    fn element(self, i: usize) -> Option<i64> {
        match self {
            Rows::Same => Some(i as i64),
            Rows::From(base) => Some((base + i) as i64),
            Rows::Ids(ids) => match ids.get(i) {
                Some(&e) => Some(e as i64),
                // Only the lengths differ: the first missing row follows the last compared one.
                None => ids.last().map(|&e| e as i64 + 1),
            },
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn check<T: Row>(
    step: &str,
    field: &str,
    a: &[T],
    b: &[T],
    what: &str,
    iteration: Option<usize>,
    index_map: Option<&[usize]>,
    array: &str,
    rows: Rows<'_>,
) -> Option<Divergence> {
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
        array: Some(array.into()),
        element: rows.element(i),
    })
}

#[allow(clippy::too_many_arguments)]
fn whole(step: &str, field: &str, iteration: Option<usize>, a: Val, b: Val, what: &str, array: &str, element: Option<i64>) -> Divergence {
    Divergence { step: step.into(), field: field.into(), index: None, iteration, a, b, what: what.into(), array: Some(array.into()), element }
}

fn gather<T: Copy>(values: &[T], ids: &[usize]) -> Vec<T> {
    ids.iter().filter_map(|&i| values.get(i).copied()).collect()
}

/// Whether iteration k's slice of the iteration arrays lies inside them.
fn sound(t: &Trace, k: usize) -> bool {
    let (lo, hi) = (t.offsets[k], t.offsets[k + 1]);
    let n = [t.clusters.len(), t.nn.len(), t.distance.len(), t.new_node.len(), t.next_position.len()];
    lo <= hi && n.iter().all(|&len| hi <= len)
}

/// None when the two traces record the same run bit for bit; else the first divergence.
pub fn first_divergence(a: &Trace, b: &Trace) -> Option<Divergence> {
    for key in ["config", "primitives"] {
        let (va, vb) = (a.meta.get(key).cloned().unwrap_or(Value::Null), b.meta.get(key).cloned().unwrap_or(Value::Null));
        if va != vb {
            return Some(whole("input", key, None, Val::Json(va), Val::Json(vb), "cluster", &format!("meta/{key}"), None));
        }
    }
    let same = Rows::Same;
    let d = check("boxes", "frame/exponent", &[a.exponent], &[b.exponent], "axis", None, None, "frame/exponent", same)
        .or_else(|| check("morton_codes", "morton/frame_lo", &a.frame_lo, &b.frame_lo, "axis", None, None, "morton/frame_lo", same))
        .or_else(|| check("morton_codes", "morton/frame_hi", &a.frame_hi, &b.frame_hi, "axis", None, None, "morton/frame_hi", same))
        .or_else(|| check("morton_codes", "morton/frame_scale", &a.frame_scale, &b.frame_scale, "axis", None, None, "morton/frame_scale", same))
        .or_else(|| check("morton_codes", "code", &a.codes, &b.codes, "primitive", None, None, "morton/codes", same))
        .or_else(|| check("sort", "order", &a.order, &b.order, "position", None, None, "sort/order", same))
        .or_else(|| {
            let leaves = a.first_leaf()..a.node_count();
            let (la, lb) = (a.node_lo.get(leaves.clone())?, b.node_lo.get(leaves.clone()).unwrap_or(&[]));
            let (ha, hb) = (a.node_hi.get(leaves.clone())?, b.node_hi.get(leaves).unwrap_or(&[]));
            let rows = Rows::From(a.first_leaf());
            check("sort", "leaf lo", la, lb, "position", None, None, "nodes/lo", rows).or_else(|| check("sort", "leaf hi", ha, hb, "position", None, None, "nodes/hi", rows))
        });
    if d.is_some() {
        return d;
    }
    for k in 0..a.iterations().min(b.iterations()) {
        let it = Some(k);
        if a.offsets[k] != b.offsets[k] {
            let (x, y) = (Val::Int(a.offsets[k] as i64), Val::Int(b.offsets[k] as i64));
            return Some(whole("compaction", "start", it, x, y, "entry", "iterations/offsets", Some(k as i64)));
        }
        // A trace built in memory (the tests, a tool) may hold offsets its arrays do not: the walk
        // stops there and the whole-array pass below names the offsets.
        if !sound(a, k) || !sound(b, k) {
            return every_array(a, b).or_else(|| every_meta(a, b));
        }
        let (ia, ib) = (a.iteration(k), b.iteration(k));
        let count = ia.len().min(ib.len());
        let rows = Rows::From(a.offsets[k]);
        // The cluster array iteration k starts from is what compaction k-1 (or the sort) left.
        let (from, at) = if k == 0 { ("sort", None) } else { ("compaction", Some(k - 1)) };
        let d = check(from, "clusters", &ia.clusters[..count], &ib.clusters[..count], "cluster", at, None, "iterations/clusters", rows)
            .or_else(|| check("nearest_neighbours", "nn", &ia.nn[..count], &ib.nn[..count], "cluster", it, None, "iterations/nn", rows))
            .or_else(|| check("nearest_neighbours", "distance", &ia.distance[..count], &ib.distance[..count], "cluster", it, None, "iterations/distance", rows))
            .or_else(|| check("mutual_merges", "new_node", &ia.new_node[..count], &ib.new_node[..count], "cluster", it, None, "iterations/new_node", rows))
            .or_else(|| {
                let slots: Vec<usize> = (0..ia.len()).filter(|&i| ia.new_node[i] >= 0).collect();
                let ids: Vec<usize> = slots.iter().map(|&i| ia.new_node[i] as usize).collect();
                let (s, r) = (Some(slots.as_slice()), Rows::Ids(&ids));
                check("mutual_merges", "node left", &gather(&a.left, &ids), &gather(&b.left, &ids), "cluster", it, s, "nodes/left", r)
                    .or_else(|| check("mutual_merges", "node right", &gather(&a.right, &ids), &gather(&b.right, &ids), "cluster", it, s, "nodes/right", r))
                    .or_else(|| check("mutual_merges", "node lo", &gather(&a.node_lo, &ids), &gather(&b.node_lo, &ids), "cluster", it, s, "nodes/lo", r))
                    .or_else(|| check("mutual_merges", "node hi", &gather(&a.node_hi, &ids), &gather(&b.node_hi, &ids), "cluster", it, s, "nodes/hi", r))
            })
            .or_else(|| check("compaction", "next_position", &ia.next_position[..count], &ib.next_position[..count], "cluster", it, None, "iterations/next_position", rows));
        if d.is_some() {
            return d;
        }
        if ia.len() != ib.len() {
            let (x, y) = (Val::Int(ia.len() as i64), Val::Int(ib.len() as i64));
            return Some(whole("compaction", "cluster count", it, x, y, "entry", "iterations/offsets", Some(k as i64 + 1)));
        }
    }
    if a.iterations() != b.iterations() {
        let k = a.iterations().min(b.iterations());
        let (x, y) = (Val::Int(a.iterations() as i64), Val::Int(b.iterations() as i64));
        return Some(whole("compaction", "count", Some(k), x, y, "cluster", "iterations/offsets", Some(k as i64 + 1)));
    }
    match (&a.collapse, &b.collapse) {
        (Some(_), None) | (None, Some(_)) => {
            let (x, y) = (Val::Bool(a.collapse.is_some()), Val::Bool(b.collapse.is_some()));
            return Some(whole("collapse", "present", None, x, y, "cluster", "collapse/state", None));
        }
        (Some(ca), Some(cb)) => {
            let c = |f: &str| format!("collapse/{f}");
            let d = check("collapse", "primitives", &ca.primitives, &cb.primitives, "node", None, None, &c("primitives"), same)
                .or_else(|| check("collapse", "area", &ca.area, &cb.area, "node", None, None, &c("area"), same))
                .or_else(|| check("collapse", "cost_leaf", &ca.cost_leaf, &cb.cost_leaf, "node", None, None, &c("cost_leaf"), same))
                .or_else(|| check("collapse", "cost_interior", &ca.cost_interior, &cb.cost_interior, "node", None, None, &c("cost_interior"), same))
                .or_else(|| check("collapse", "cost", &ca.cost, &cb.cost, "node", None, None, &c("cost"), same))
                .or_else(|| check("collapse", "collapsible", &ca.collapsible, &cb.collapsible, "node", None, None, &c("collapsible"), same))
                .or_else(|| check("collapse", "state", &ca.state, &cb.state, "node", None, None, &c("state"), same))
                .or_else(|| check("collapse", "new_id", &ca.new_id, &cb.new_id, "node", None, None, &c("new_id"), same));
            if d.is_some() {
                return d;
            }
        }
        (None, None) => {}
    }
    let (x, y) = (&a.bvh, &b.bvh);
    check("bvh", "lo", &x.lo, &y.lo, "node", None, None, "bvh/lo", same)
        .or_else(|| check("bvh", "hi", &x.hi, &y.hi, "node", None, None, "bvh/hi", same))
        .or_else(|| check("bvh", "left", &x.left, &y.left, "node", None, None, "bvh/left", same))
        .or_else(|| check("bvh", "right", &x.right, &y.right, "node", None, None, "bvh/right", same))
        .or_else(|| check("bvh", "first", &x.first, &y.first, "node", None, None, "bvh/first", same))
        .or_else(|| check("bvh", "count", &x.count, &y.count, "node", None, None, "bvh/count", same))
        .or_else(|| check("bvh", "prims", &x.prims, &y.prims, "prims entry", None, None, "bvh/prims", same))
        .or_else(|| every_array(a, b))
        .or_else(|| every_meta(a, b))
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
        let d = check("nearest_neighbours", "nn", &[1, 2], &[1, 2, 3], "cluster", Some(4), None, "iterations/nn", Rows::From(10)).unwrap();
        assert_eq!(d.to_string(), "first divergence at iteration 4, step nearest_neighbours, cluster 2: nn is '<missing>' in A, 3 in B");
        assert_eq!(d.location(), "iterations/nn[12]");
    }
}
