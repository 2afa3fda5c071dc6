//! The whole-array pass of the diff, after the pipeline's walk (mod.rs), mirroring
//! reference/spec/compare.py compare_all_arrays and compare_meta: every array of the two traces by
//! its name in the archive (presence, dtype and row shape, then the first differing row, each row
//! printed as a list as numpy's tolist does), then every meta entry but the writer's name and the
//! array listing. The arrays are borrowed from the typed fields of the Trace, never copied.

use super::{Divergence, Val, whole};
use crate::npy::RawArray;
use crate::trace::Trace;

/// The elements of one array of a trace, borrowed from the typed fields (nothing is copied).
#[derive(Clone, Copy)]
enum Elements<'a> {
    I32(&'a [i32]),
    U64(&'a [u64]),
    Offsets(&'a [usize]),
    F32(&'a [f32]),
    U8(&'a [u8]),
    Raw(&'a RawArray),
}

/// One array as compare.py's compare_all_arrays sees it: dtype, shape, and rows of elements.
#[derive(Clone)]
struct ArrayView<'a> {
    descr: String,
    shape: Vec<usize>,
    elements: Elements<'a>,
}

impl ArrayView<'_> {
    fn row_len(&self) -> usize {
        self.shape.iter().skip(1).product()
    }

    fn rows(&self) -> usize {
        if self.shape.is_empty() { 1 } else { self.shape[0] }
    }

    fn bits(&self, j: usize) -> u64 {
        match self.elements {
            Elements::I32(v) => v[j] as u32 as u64,
            Elements::U64(v) => v[j],
            Elements::Offsets(v) => v[j] as u64,
            Elements::F32(v) => v[j].to_bits() as u64,
            Elements::U8(v) => v[j] as u64,
            Elements::Raw(r) => {
                let item = crate::npy::item_size(&r.descr).unwrap_or(1);
                r.data[j * item..(j + 1) * item].iter().rev().fold(0u64, |h, &b| (h << 8) | b as u64)
            }
        }
    }

    fn val(&self, j: usize) -> Val {
        match self.elements {
            Elements::I32(v) => Val::Int(v[j] as i64),
            Elements::U64(v) => Val::Int(v[j] as i64),
            Elements::Offsets(v) => Val::Int(v[j] as i64),
            Elements::F32(v) => Val::Float(v[j] as f64),
            Elements::U8(v) => Val::Int(v[j] as i64),
            Elements::Raw(r) => raw_element(r, j).unwrap_or(Val::Text("<missing>".into())),
        }
    }

    fn row_bits(&self, i: usize) -> impl Iterator<Item = u64> + '_ {
        let w = self.row_len();
        (i * w..(i + 1) * w).map(move |j| self.bits(j))
    }

    fn row(&self, i: usize) -> Val {
        let w = self.row_len();
        Val::List((i * w..(i + 1) * w).map(|j| self.val(j)).collect())
    }
}

/// Every array of a trace by its name in the archive, sorted as compare_all_arrays walks them.
fn arrays(t: &Trace) -> Vec<(String, ArrayView<'_>)> {
    let (n, m, s, b) = (t.primitives, t.node_count(), t.clusters.len(), t.bvh.lo.len());
    let v = |descr: &str, shape: Vec<usize>, elements| ArrayView { descr: descr.into(), shape, elements };
    let mut out: Vec<(String, ArrayView<'_>)> = vec![
        ("frame/exponent".into(), v("<i4", vec![1], Elements::I32(std::slice::from_ref(&t.exponent)))),
        ("morton/frame_lo".into(), v("<f4", vec![3], Elements::F32(&t.frame_lo))),
        ("morton/frame_hi".into(), v("<f4", vec![3], Elements::F32(&t.frame_hi))),
        ("morton/frame_scale".into(), v("<f4", vec![3], Elements::F32(&t.frame_scale))),
        ("morton/codes".into(), v("<u8", vec![t.codes.len()], Elements::U64(&t.codes))),
        ("sort/order".into(), v("<i4", vec![t.order.len()], Elements::I32(&t.order))),
        ("nodes/lo".into(), v("<f4", vec![m, 3], Elements::F32(t.node_lo.as_flattened()))),
        ("nodes/hi".into(), v("<f4", vec![t.node_hi.len(), 3], Elements::F32(t.node_hi.as_flattened()))),
        ("nodes/left".into(), v("<i4", vec![t.left.len()], Elements::I32(&t.left))),
        ("nodes/right".into(), v("<i4", vec![t.right.len()], Elements::I32(&t.right))),
        ("iterations/offsets".into(), v("<i8", vec![t.offsets.len()], Elements::Offsets(&t.offsets))),
        ("iterations/clusters".into(), v("<i4", vec![s], Elements::I32(&t.clusters))),
        ("iterations/nn".into(), v("<i4", vec![t.nn.len()], Elements::I32(&t.nn))),
        ("iterations/distance".into(), v("<f4", vec![t.distance.len()], Elements::F32(&t.distance))),
        ("iterations/new_node".into(), v("<i4", vec![t.new_node.len()], Elements::I32(&t.new_node))),
        ("iterations/next_position".into(), v("<i4", vec![t.next_position.len()], Elements::I32(&t.next_position))),
        ("bvh/lo".into(), v("<f4", vec![b, 3], Elements::F32(t.bvh.lo.as_flattened()))),
        ("bvh/hi".into(), v("<f4", vec![t.bvh.hi.len(), 3], Elements::F32(t.bvh.hi.as_flattened()))),
        ("bvh/left".into(), v("<i4", vec![t.bvh.left.len()], Elements::I32(&t.bvh.left))),
        ("bvh/right".into(), v("<i4", vec![t.bvh.right.len()], Elements::I32(&t.bvh.right))),
        ("bvh/first".into(), v("<i4", vec![t.bvh.first.len()], Elements::I32(&t.bvh.first))),
        ("bvh/count".into(), v("<i4", vec![t.bvh.count.len()], Elements::I32(&t.bvh.count))),
        ("bvh/prims".into(), v("<i4", vec![t.bvh.prims.len()], Elements::I32(&t.bvh.prims))),
    ];
    if let Some(c) = &t.collapse {
        out.extend([
            ("collapse/primitives".to_string(), v("<i4", vec![c.primitives.len()], Elements::I32(&c.primitives))),
            ("collapse/area".into(), v("<f4", vec![c.area.len()], Elements::F32(&c.area))),
            ("collapse/cost_leaf".into(), v("<f4", vec![c.cost_leaf.len()], Elements::F32(&c.cost_leaf))),
            ("collapse/cost_interior".into(), v("<f4", vec![c.cost_interior.len()], Elements::F32(&c.cost_interior))),
            ("collapse/cost".into(), v("<f4", vec![c.cost.len()], Elements::F32(&c.cost))),
            ("collapse/collapsible".into(), v("|u1", vec![c.collapsible.len()], Elements::U8(&c.collapsible))),
            ("collapse/state".into(), v("|u1", vec![c.state.len()], Elements::U8(&c.state))),
            ("collapse/new_id".into(), v("<i4", vec![c.new_id.len()], Elements::I32(&c.new_id))),
        ]);
    }
    if let Some(tri) = &t.triangles {
        out.push(("scene/triangles".into(), v("<f4", vec![tri.len(), 3, 3], Elements::F32(tri.as_flattened().as_flattened()))));
    }
    for (name, raw) in &t.extra {
        out.push((name.clone(), v(&raw.descr, raw.shape.clone(), Elements::Raw(raw))));
    }
    let _ = n;
    out.sort_by(|x, y| x.0.cmp(&y.0));
    out
}

/// The names of every array a trace holds, sorted.
pub fn array_names(t: &Trace) -> Vec<String> {
    arrays(t).into_iter().map(|(name, _)| name).collect()
}

/// Arrays only one trace may carry (the input kept for 3D views): compared when both have them.
const OPTIONAL_ARRAYS: [&str; 1] = ["scene/triangles"];

/// compare.py's step of a whole-array difference: trace.py STEP_OF for the arrays a step records,
/// else the place (STEP_OF_GROUP).
fn step_of_group(name: &str) -> &'static str {
    match name {
        "frame/exponent" => return "boxes",
        "sort/order" => return "sort",
        "iterations/nn" | "iterations/distance" => return "nearest_neighbours",
        "iterations/new_node" | "nodes/lo" | "nodes/hi" | "nodes/left" | "nodes/right" => return "mutual_merges",
        "iterations/offsets" | "iterations/clusters" | "iterations/next_position" => return "compaction",
        _ => {}
    }
    match name.split('/').next().unwrap_or("") {
        "morton" => "morton_codes",
        "collapse" => "collapse",
        "bvh" => "bvh",
        "scene" => "input",
        _ => "arrays",
    }
}

/// compare_all_arrays: every array whole (presence, dtype and row shape, then the first differing
/// row), so what the walk does not visit is compared too.
pub(super) fn every_array(a: &Trace, b: &Trace) -> Option<Divergence> {
    let (xa, xb) = (arrays(a), arrays(b));
    let mut names: Vec<&String> = xa.iter().chain(xb.iter()).map(|(n, _)| n).collect();
    names.sort();
    names.dedup();
    for name in names {
        let step = step_of_group(name);
        let (va, vb) = (xa.iter().find(|(n, _)| n == name).map(|x| &x.1), xb.iter().find(|(n, _)| n == name).map(|x| &x.1));
        let (va, vb) = match (va, vb) {
            (Some(x), Some(y)) => (x, y),
            _ if OPTIONAL_ARRAYS.contains(&name.as_str()) => continue,
            _ => return Some(Divergence { index: None, ..whole(step, &format!("{name} present"), None, Val::Bool(va.is_some()), Val::Bool(vb.is_some()), "array", name, None) }),
        };
        if va.descr != vb.descr || va.shape.get(1..) != vb.shape.get(1..) {
            let layout = |v: &ArrayView<'_>| Val::Text(format!("{}{:?}", v.descr, v.shape));
            return Some(whole(step, &format!("{name} layout"), None, layout(va), layout(vb), "array", name, None));
        }
        let n = va.rows().min(vb.rows());
        let i = (0..n).find(|&i| !va.row_bits(i).eq(vb.row_bits(i))).or((va.rows() != vb.rows()).then_some(n));
        if let Some(i) = i {
            let at = |v: &ArrayView<'_>| if i < v.rows() { v.row(i) } else { Val::Text("<missing>".into()) };
            return Some(Divergence {
                step: step.into(),
                field: name.clone(),
                index: Some(i as i64),
                iteration: None,
                a: at(va),
                b: at(vb),
                what: "entry".into(),
                array: Some(name.clone()),
                element: Some(i as i64),
            });
        }
    }
    None
}

/// compare_meta: every meta entry but the writer's name and the array listing.
pub(super) fn every_meta(a: &Trace, b: &Trace) -> Option<Divergence> {
    let keys = |t: &Trace| t.meta.as_object().map(|o| o.keys().cloned().collect::<Vec<_>>()).unwrap_or_default();
    let mut all = keys(a);
    all.extend(keys(b));
    all.sort();
    all.dedup();
    for key in all {
        if ["execution", "created_by", "arrays"].contains(&key.as_str()) {
            continue;
        }
        let get = |t: &Trace| t.meta.get(&key).cloned().map_or(Val::Text("<missing>".into()), Val::Json);
        let (va, vb) = (a.meta.get(&key), b.meta.get(&key));
        if va != vb {
            return Some(whole("meta", &key, None, get(a), get(b), "entry", &format!("meta/{key}"), None));
        }
    }
    None
}

/// Element i of an array the debugger does not draw, decoded by its dtype.
fn raw_element(raw: &RawArray, i: usize) -> Option<Val> {
    let item = crate::npy::item_size(&raw.descr)?;
    let b = raw.data.get(i * item..(i + 1) * item)?;
    let mut w = [0u8; 8];
    w[..item].copy_from_slice(b);
    let signed = i64::from_le_bytes(w) << (64 - 8 * item) >> (64 - 8 * item);
    Some(match (raw.descr.as_bytes().get(1).copied(), item) {
        (Some(b'f'), 4) => Val::Float(f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64),
        (Some(b'f'), 8) => Val::Float(f64::from_le_bytes(w)),
        (Some(b'i'), _) => Val::Int(signed),
        (Some(b'b'), _) => Val::Bool(b[0] != 0),
        _ => Val::Int(u64::from_le_bytes(w) as i64),
    })
}

