//! The scene in 2D: the primitives and the clusters of the current step projected on two axes,
//! with nearest-neighbour arrows, mutual pairs, the merges, the next array after compaction, the
//! collapsed leaves, and the selection with its search window.
//!
//! Scale: everything is culled to the visible rectangle; boxes smaller than a few pixels go into a
//! density grid instead of being drawn one by one; arrows are decimated to a fixed budget. So a
//! frame costs about the same for 6k and 200k primitives.

use std::sync::Arc;

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, Ui, pos2, vec2};

use crate::session::{Action, Reply, Run, Session};
use crate::steps::{Phase, Step};
use crate::views::memory::{self, Side};
use crate::trace::STATE_LEAF;
use crate::views::colors::{self, with_alpha};
use crate::views::paint::{DensityGrid, MeshBuilder, paint_texture, ramp};

/// (horizontal axis, vertical axis, name) of each projection.
pub const AXES: [(usize, usize, &str); 3] = [(0, 1, "x–y"), (0, 2, "x–z"), (2, 1, "z–y")];
/// Boxes smaller than SMALL pixels go into density grids of CELL-pixel cells.
const CELL: f32 = 2.0;
const SMALL: f32 = 5.0;
const MAX_ARROWS: usize = 4000;
const MAX_OUTLINES: usize = 12_000;
const MAX_TRIANGLES: usize = 40_000;

/// The camera and caches of one scene view (A or B), kept in egui memory between frames. The
/// projection, the layers shown and "Fit" come from the session's view options; both sides share
/// one camera (the same pan and zoom), each has its own textures.
#[derive(Clone)]
struct SceneState {
    /// Pixels per unit relative to the fitted view.
    zoom: f32,
    center: Option<[f32; 2]>,
    /// The (projection, fit count, trace) the camera was fitted for: a change refits it.
    fitted: Option<(usize, u32, String)>,
    /// The last frame's projection per side (for tests and tools that click on a cluster).
    last_camera: [Option<Camera>; 2],
    /// Per side (A, B): the density textures (primitives, clusters), updated in place.
    textures: [[Option<egui::TextureHandle>; 2]; 2],
    /// Per side: the primitives' layer, which only changes with the camera, so stepping reuses it.
    backdrops: [Option<(String, Arc<egui::Mesh>, bool)>; 2],
}

impl Default for SceneState {
    fn default() -> Self {
        SceneState { zoom: 1.0, center: None, fitted: None, last_camera: [None; 2], textures: Default::default(), backdrops: Default::default() }
    }
}

fn state_id() -> egui::Id {
    egui::Id::unique("ploc-scene")
}

/// Where the scene of `side` projected the world in the last frame drawn with `ctx`.
pub fn last_camera(ctx: &egui::Context, side: Side) -> Option<Camera> {
    memory::peek::<SceneState>(ctx, state_id()).and_then(|s| s.last_camera[side.index()])
}

/// The projection of world boxes onto the view rectangle.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    pub rect: Rect,
    pub center: [f32; 2],
    pub scale: f32,
    pub u: usize,
    pub v: usize,
}

impl Camera {
    pub fn point(&self, p: [f32; 3]) -> Pos2 {
        pos2(
            self.rect.center().x + (p[self.u] - self.center[0]) * self.scale,
            self.rect.center().y - (p[self.v] - self.center[1]) * self.scale,
        )
    }

    pub fn boxed(&self, lo: [f32; 3], hi: [f32; 3]) -> Rect {
        let (a, b) = (self.point(lo), self.point(hi));
        Rect::from_min_max(a.min(b), a.max(b))
    }

    pub fn world(&self, p: Pos2) -> [f32; 2] {
        [
            self.center[0] + (p.x - self.rect.center().x) / self.scale,
            self.center[1] - (p.y - self.rect.center().y) / self.scale,
        ]
    }
}

/// The nodes drawn (and pickable) at a step.
fn items(run: &Run, step: Step) -> Vec<usize> {
    let t = &run.trace;
    match step.phase {
        Phase::MortonCodes | Phase::Sort => (t.first_leaf()..t.node_count()).collect(),
        Phase::Collapse => match &t.collapse {
            Some(c) => (0..t.node_count()).filter(|&u| c.state[u] == STATE_LEAF).collect(),
            None => vec![],
        },
        _ => run.lineage.array(t, run.array_of(step)).iter().map(|&u| u as usize).collect(),
    }
}

/// The smallest box under the pointer, else the nearest centre within 8 pixels.
fn pick(run: &Run, cam: &Camera, items: &[usize], p: Pos2) -> Option<usize> {
    let t = &run.trace;
    let mut best: Option<(f32, usize)> = None;
    let mut nearest: Option<(f32, usize)> = None;
    for &u in items {
        let r = cam.boxed(t.node_lo[u], t.node_hi[u]);
        if r.expand(2.0).contains(p) {
            let area = r.area();
            if best.is_none_or(|(a, _)| area < a) {
                best = Some((area, u));
            }
        }
        let d = r.center().distance(p);
        if d < 8.0 && nearest.is_none_or(|(b, _)| d < b) {
            nearest = Some((d, u));
        }
    }
    best.or(nearest).map(|(_, u)| u)
}

/// The scene of run `side` at the session's step, with the session's selection.
pub fn show(ui: &mut Ui, s: &Session, side: Side) -> Reply {
    let (Some(run), Some(step)) = (side.run(s), s.current()) else { return Reply::default() };
    let mut state: SceneState = memory::take(ui, state_id());
    let reply = draw(ui, s, run, step, side, &mut state);
    memory::put(ui, state_id(), state);
    reply
}

fn draw(ui: &mut Ui, s: &Session, run: &Run, step: Step, side_: Side, state: &mut SceneState) -> Reply {
    let mut reply = Reply::default();
    let t = &run.trace;
    let options = &s.view;
    let selection = s.selection;
    let tag = side_.tag(s);
    let axes = options.axes.min(AXES.len() - 1);
    let (u, v, axis_name) = AXES[axes];
    let size = ui.available_size().max(vec2(64.0, 64.0));
    let (response, painter) = ui.allocate_painter(size, Sense::click_and_drag());
    let rect = response.rect;
    let painter = painter.with_clip_rect(rect);
    let dark = ui.visuals().dark_mode;
    painter.rect_filled(rect, 0.0, if dark { Color32::from_gray(24) } else { Color32::WHITE });

    let (lo, hi) = run.bounds;
    let fit = {
        let du = (hi[u] - lo[u]).max(f32::MIN_POSITIVE);
        let dv = (hi[v] - lo[v]).max(f32::MIN_POSITIVE);
        let s = (rect.width() / du).min(rect.height() / dv) * 0.92;
        if s.is_finite() && s > 0.0 { s } else { 1.0 }
    };
    // Refit on "Fit", a new projection or another trace (A's; B follows A's camera).
    let fit_key = (axes, options.fit, s.a.as_ref().map_or(String::new(), |a| a.trace.path.display().to_string()));
    if state.fitted.as_ref() != Some(&fit_key) || state.center.is_none() {
        state.center = Some([(lo[u] + hi[u]) * 0.5, (lo[v] + hi[v]) * 0.5]);
        state.zoom = 1.0;
        state.fitted = Some(fit_key);
    }
    let mut cam = Camera { rect, center: state.center.unwrap_or([0.0, 0.0]), scale: fit * state.zoom, u, v };

    // Pan by dragging, zoom about the pointer with the wheel (or a pinch).
    if response.dragged() {
        let d = response.drag_delta();
        cam.center = [cam.center[0] - d.x / cam.scale, cam.center[1] + d.y / cam.scale];
    }
    if response.hovered() {
        let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = (scroll * 0.003).exp() * pinch;
        if (factor - 1.0).abs() > 1e-4 {
            if let Some(p) = response.hover_pos() {
                let w = cam.world(p);
                let zoom = (state.zoom * factor).clamp(0.05, 1e6);
                cam.scale = fit * zoom;
                state.zoom = zoom;
                cam.center = [w[0] - (p.x - rect.center().x) / cam.scale, w[1] + (p.y - rect.center().y) / cam.scale];
            }
        }
    }
    if response.double_clicked() {
        reply.push(Action::SetView(crate::session::ViewOptions { fit: options.fit.wrapping_add(1), ..options.clone() }));
    }
    state.center = Some(cam.center);
    let side = side_.index();
    state.last_camera[side] = Some(cam);

    if options.backdrop {
        let key = format!("{:?} {:?} {} {u} {v} {dark} {} {}", rect, cam.center, cam.scale, t.path.display(), t.primitives);
        let [primitives_texture, _] = &mut state.textures[side];
        let fresh = !matches!(&state.backdrops[side], Some((k, _, _)) if *k == key);
        if fresh {
            let mut back = MeshBuilder::default();
            let mut back_grid = DensityGrid::new(rect, CELL);
            backdrop(run, &cam, &mut back, &mut back_grid);
            let base = colors::backdrop(ui);
            back_grid.paint(&painter, primitives_texture, "scene-primitives", |n, _| with_alpha(base, (110 + 30 * n).min(255) as u8));
            state.backdrops[side] = Some((key, Arc::new(back.mesh), !back_grid.is_empty()));
        } else if let (Some((_, _, true)), Some(texture)) = (&state.backdrops[side], primitives_texture.as_ref()) {
            paint_texture(&painter, texture, rect, CELL);
        }
        if let Some((_, mesh, _)) = &state.backdrops[side] {
            painter.add(egui::Shape::mesh(Arc::clone(mesh)));
        }
    }

    let items = items(run, step);
    let mut boxes = MeshBuilder::default();
    let mut lines = MeshBuilder::default();
    let mut grid = DensityGrid::new(rect, CELL);
    let mut labels: Vec<(Pos2, usize)> = Vec::new();
    let visible = rect.expand(1.0);
    let a = run.array_of(step);
    let mut shown = 0usize;

    match step.phase {
        Phase::MortonCodes | Phase::Sort => {
            let n = t.primitives.max(2) as f32 - 1.0;
            let bits = t.config.morton_bits.clamp(1, 63);
            for (i, &node) in items.iter().enumerate() {
                let r = cam.boxed(t.node_lo[node], t.node_hi[node]);
                if !visible.intersects(r) {
                    continue;
                }
                let value = if step.phase == Phase::MortonCodes {
                    let prim = t.order[i] as usize;
                    (t.codes[prim] as f64 / (1u64 << bits) as f64) as f32
                } else {
                    i as f32 / n
                };
                if r.width().max(r.height()) < SMALL || shown > MAX_OUTLINES {
                    grid.add(r.center(), value);
                } else {
                    boxes.rect_filled(r, with_alpha(ramp(value), 190));
                    shown += 1;
                }
            }
            grid.paint(&painter, &mut state.textures[side][1], "scene-clusters", |_, value| ramp(value));
            if step.phase == Phase::Sort {
                morton_curve(run, &cam, &mut lines, if dark { Color32::from_gray(230) } else { Color32::from_gray(30) });
            } else {
                let s = crate::geometry::frame_scale(t.exponent);
                let w = |p: [f32; 3]| [p[0] / s, p[1] / s, p[2] / s];
                let r = cam.boxed(w(t.frame_lo), w(t.frame_hi));
                painter.add(egui::Shape::dashed_line(&[r.left_top(), r.right_top(), r.right_bottom(), r.left_bottom(), r.left_top()], Stroke::new(1.0, colors::ARROW), 6.0, 4.0));
            }
        }
        Phase::NearestNeighbours | Phase::MutualMerges | Phase::Compaction | Phase::Collapse => {
            let merge = step.phase == Phase::MutualMerges;
            let it = (a < t.iterations()).then(|| t.iteration(a));
            // Many overlapping outlines read better lighter.
            let cluster_outline = if items.len() > 400 { with_alpha(colors::CLUSTER, 140) } else { colors::CLUSTER };
            let mut arrows: Vec<(Pos2, Pos2, bool)> = Vec::new();
            for (j, &node) in items.iter().enumerate() {
                let r = cam.boxed(t.node_lo[node], t.node_hi[node]);
                if !visible.intersects(r) {
                    continue;
                }
                let small = r.width().max(r.height()) < SMALL;
                let color = match step.phase {
                    Phase::Compaction if run.lineage.created[node] == step.iteration.map_or(-2, |k| k as i32) => colors::NEW_NODE,
                    Phase::Collapse => colors::LEAF,
                    Phase::MutualMerges => with_alpha(colors::CLUSTER, 120),
                    _ => cluster_outline,
                };
                if small || shown > MAX_OUTLINES {
                    grid.add(r.center(), 0.0);
                } else {
                    if step.phase == Phase::Collapse {
                        boxes.rect_filled(r, with_alpha(colors::LEAF, 28));
                    }
                    boxes.rect_outline(r, 1.0, color);
                    labels.push((r.left_top(), node));
                    shown += 1;
                }
                let Some(it) = it.filter(|_| matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges)) else { continue };
                let nn = it.nn[j] as usize;
                let mutual = it.nn[nn] as usize == j;
                if merge && mutual && j < nn {
                    let new = it.new_node[j];
                    if new >= 0 {
                        let nr = cam.boxed(t.node_lo[new as usize], t.node_hi[new as usize]);
                        if nr.width().max(nr.height()) >= SMALL && shown <= MAX_OUTLINES {
                            boxes.rect_filled(nr, with_alpha(colors::NEW_NODE, 50));
                            boxes.rect_outline(nr, 1.5, colors::NEW_NODE);
                            shown += 1;
                        }
                    }
                }
                if options.arrows && (!merge || mutual) {
                    let other = it.clusters[nn] as usize;
                    let q = cam.boxed(t.node_lo[other], t.node_hi[other]).center();
                    if mutual && j > nn {
                        continue; // one line per mutual pair
                    }
                    arrows.push((r.center(), q, mutual));
                }
            }
            let stride = arrows.len().div_ceil(MAX_ARROWS).max(1);
            for (p, q, mutual) in arrows.into_iter().step_by(stride) {
                if mutual {
                    lines.line(p, q, 2.0, colors::MUTUAL);
                } else {
                    lines.arrow(p, q, 1.0, with_alpha(colors::ARROW, 200));
                }
            }
            let cluster = if step.phase == Phase::Collapse { colors::LEAF } else { colors::CLUSTER };
            grid.paint(&painter, &mut state.textures[side][1], "scene-clusters", |n, _| with_alpha(cluster, (120 + 30 * n).min(255) as u8));
        }
    }
    painter.add(boxes.into_shape());
    painter.add(lines.into_shape());
    if labels.len() <= 200 {
        for (p, node) in labels {
            painter.text(p + vec2(2.0, 1.0), Align2::LEFT_TOP, node.to_string(), FontId::proportional(10.0), with_alpha(colors::ARROW, 230));
        }
    }

    // The selection: its clusters at this step, its own box, its search window and choice.
    if let Some(sel) = selection.filter(|&s| s < t.node_count()) {
        let mut over = MeshBuilder::default();
        let own = cam.boxed(t.node_lo[sel], t.node_hi[sel]);
        let parts = if matches!(step.phase, Phase::MortonCodes | Phase::Sort | Phase::Collapse) { vec![sel] } else { run.lineage.clusters_of(t, sel, a, 5000) };
        for &c in &parts {
            let r = cam.boxed(t.node_lo[c], t.node_hi[c]);
            over.rect_filled(r, with_alpha(colors::SELECTED, 45));
            over.rect_outline(r, 2.5, colors::SELECTED);
        }
        if !parts.contains(&sel) {
            painter.rect_stroke(own, 0.0, Stroke::new(1.0, colors::SELECTED), egui::StrokeKind::Middle);
        }
        if options.window && matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges) && a < t.iterations() {
            if let Some((holder, s)) = run.lineage.holder(t, sel, a) {
                let it = t.iteration(a);
                let own = cam.boxed(t.node_lo[holder], t.node_hi[holder]);
                let r = t.config.radius_at(a);
                for j in s.saturating_sub(r)..(s + r + 1).min(it.len()) {
                    if j != s {
                        let c = it.clusters[j] as usize;
                        over.rect_outline(cam.boxed(t.node_lo[c], t.node_hi[c]), 1.5, colors::WINDOW);
                    }
                }
                let nn = it.clusters[it.nn[s] as usize] as usize;
                let q = cam.boxed(t.node_lo[nn], t.node_hi[nn]);
                over.rect_outline(q, 2.0, colors::CHOSEN);
                over.arrow(own.center(), q.center(), 2.5, colors::CHOSEN);
            }
        }
        painter.add(over.into_shape());
    }

    // Heading and hints.
    let count = match step.phase {
        Phase::MortonCodes | Phase::Sort => format!("{} primitives", t.primitives),
        Phase::Collapse => format!("{} BVH leaves", items.len()),
        _ => format!("{} clusters", items.len()),
    };
    let head = match tag {
        Some(tag) => format!("{tag} · {} · {step} · {count}", run.label()),
        None => format!("{step} · {count}"),
    };
    let text_color = ui.visuals().text_color();
    painter.text(rect.left_top() + vec2(8.0, 6.0), Align2::LEFT_TOP, head, FontId::proportional(14.0), text_color);
    painter.text(
        rect.left_bottom() + vec2(8.0, -6.0),
        Align2::LEFT_BOTTOM,
        format!("{axis_name} projection · drag to pan, scroll to zoom, double-click to fit, click to select"),
        FontId::proportional(11.0),
        ui.visuals().weak_text_color(),
    );

    if response.hovered() || response.clicked() {
        if let Some(p) = response.hover_pos().or(response.interact_pointer_pos()) {
            let hit = pick(run, &cam, &items, p);
            if response.clicked() {
                reply.push(Action::Select(hit));
            }
            if let Some(node) = hit {
                let text = describe(run, step, node);
                response.on_hover_text_at_pointer(text);
            }
        }
    }
    reply
}

fn describe(run: &Run, step: Step, node: usize) -> String {
    let t = &run.trace;
    let a = run.array_of(step);
    let mut s = format!("node {node}");
    if let Some(slot) = run.lineage.slot(t, node, a) {
        s.push_str(&format!(", slot {slot}"));
        if a < t.iterations() && matches!(step.phase, Phase::NearestNeighbours | Phase::MutualMerges) {
            let it = t.iteration(a);
            let nn = it.nn[slot] as usize;
            s.push_str(&format!("\nnearest neighbour: node {} (slot {nn}), d = {:.4e}", it.clusters[nn], it.distance[slot]));
            if it.is_mutual(slot) {
                s.push_str("\nmutual pair: merges");
            }
        }
    }
    if run.lineage.is_leaf(t, node) {
        s.push_str(&format!("\nprimitive {}", t.order[node - t.first_leaf()]));
    }
    s
}

/// The primitives, faint: triangles when the trace holds them, else the leaf boxes.
fn backdrop(run: &Run, cam: &Camera, out: &mut MeshBuilder, grid: &mut DensityGrid) {
    let t = &run.trace;
    let color = with_alpha(Color32::from_gray(150), 60);
    let visible = cam.rect.expand(1.0);
    let mut drawn = 0usize;
    if let Some(tris) = &t.triangles {
        for tri in tris {
            let (a, b, c) = (cam.point(tri[0]), cam.point(tri[1]), cam.point(tri[2]));
            let r = Rect::from_min_max(a.min(b).min(c), a.max(b).max(c));
            if !visible.intersects(r) {
                continue;
            }
            if r.width().max(r.height()) < SMALL || drawn > MAX_TRIANGLES {
                grid.add(r.center(), 0.0);
            } else {
                out.triangle(a, b, c, color);
                drawn += 1;
            }
        }
    } else {
        for u in t.first_leaf()..t.node_count() {
            let r = cam.boxed(t.node_lo[u], t.node_hi[u]);
            if !visible.intersects(r) {
                continue;
            }
            if r.width().max(r.height()) < SMALL || drawn > MAX_TRIANGLES {
                grid.add(r.center(), 0.0);
            } else {
                out.rect_filled(r, color);
                drawn += 1;
            }
        }
    }
}

/// The Morton curve: the sorted primitives' centres joined in order, points closer than 2 px merged.
fn morton_curve(run: &Run, cam: &Camera, out: &mut MeshBuilder, color: Color32) {
    let t = &run.trace;
    let mut last: Option<Pos2> = None;
    let color = with_alpha(color, 150);
    for u in t.first_leaf()..t.node_count() {
        let p = cam.boxed(t.node_lo[u], t.node_hi[u]).center();
        match last {
            None => last = Some(p),
            Some(q) if q.distance_sq(p) >= 9.0 || u + 1 == t.node_count() => {
                if cam.rect.intersects(Rect::from_two_pos(p, q)) {
                    out.line(q, p, 1.0, color);
                }
                last = Some(p);
            }
            _ => {}
        }
    }
}
