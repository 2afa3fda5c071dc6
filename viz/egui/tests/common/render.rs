//! A small software renderer for the image snapshots: egui's own tessellation of the last frame,
//! rasterised on the CPU (triangles with per-vertex colours and textures, premultiplied alpha,
//! blended in gamma space as egui's renderers do), and a PNG comparison with a tolerance. It
//! replaces egui_kittest's wgpu renderer, whose GPU stack (wgpu, naga, a Vulkan driver) was a
//! quarter of a cold `make test` build for three 480x300 pictures. The renderer is deterministic
//! (plain f32 arithmetic, no GPU driver), so the reference images are what it draws.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use egui::epaint::{ClippedPrimitive, Primitive};
use egui::{Color32, TextureId, TexturesDelta};
use egui_kittest::TestRenderer;

/// The textures egui has uploaded so far, shared between the harness (which feeds the deltas)
/// and `render`.
#[derive(Clone, Default)]
pub struct Textures(Rc<RefCell<HashMap<TextureId, (egui::ColorImage, egui::TextureOptions)>>>);

impl TestRenderer for Textures {
    fn handle_delta(&mut self, delta: &mut TexturesDelta) {
        let mut map = self.0.borrow_mut();
        let mut set: Vec<_> = delta.set.drain().flat_map(|(id, deltas)| deltas.into_iter().map(move |d| (id, d))).collect();
        // Whole images first, then the patches on them.
        set.sort_by_key(|(_, d)| d.pos.is_some());
        for (id, d) in set {
            let egui::ImageData::Color(image) = &d.image;
            match d.pos {
                None => {
                    map.insert(id, ((**image).clone(), d.options));
                }
                Some([x0, y0]) => {
                    if let Some((target, _)) = map.get_mut(&id) {
                        for y in 0..image.size[1] {
                            for x in 0..image.size[0] {
                                let (tx, ty) = (x0 + x, y0 + y);
                                if tx < target.size[0] && ty < target.size[1] {
                                    target.pixels[ty * target.size[0] + tx] = image.pixels[y * image.size[0] + x];
                                }
                            }
                        }
                    }
                }
            }
        }
        for id in delta.free.drain() {
            map.remove(&id);
        }
    }
}

/// An RGBA8 picture, row by row.
pub struct Picture {
    pub width: usize,
    pub height: usize,
    pub rgba: Vec<[f32; 4]>,
}

impl Picture {
    pub fn bytes(&self) -> Vec<u8> {
        self.rgba.iter().flat_map(|p| p.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)).collect()
    }
}

fn color(c: Color32) -> [f32; 4] {
    [c.r() as f32 / 255.0, c.g() as f32 / 255.0, c.b() as f32 / 255.0, c.a() as f32 / 255.0]
}

fn sample(image: &egui::ColorImage, options: &egui::TextureOptions, u: f32, v: f32) -> [f32; 4] {
    let (w, h) = (image.size[0], image.size[1]);
    if w == 0 || h == 0 {
        return [1.0; 4];
    }
    let at = |x: i64, y: i64| color(image.pixels[(y.clamp(0, h as i64 - 1) as usize) * w + x.clamp(0, w as i64 - 1) as usize]);
    let (x, y) = (u * w as f32 - 0.5, v * h as f32 - 0.5);
    if options.magnification == egui::TextureFilter::Nearest {
        return at((x + 0.5).floor() as i64, (y + 0.5).floor() as i64);
    }
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let (a, b, c, d) = (at(x0, y0), at(x0 + 1, y0), at(x0, y0 + 1), at(x0 + 1, y0 + 1));
    std::array::from_fn(|k| (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy)
}

/// Rasterise the primitives of a frame `width` x `height` pixels large.
pub fn rasterise(primitives: &[ClippedPrimitive], textures: &Textures, width: usize, height: usize, ppp: f32) -> Picture {
    let mut out = Picture { width, height, rgba: vec![[0.0; 4]; width * height] };
    let textures = textures.0.borrow();
    for p in primitives {
        let Primitive::Mesh(mesh) = &p.primitive else { continue };
        let clip = p.clip_rect;
        let (cx0, cy0) = ((clip.min.x * ppp).round().max(0.0) as usize, (clip.min.y * ppp).round().max(0.0) as usize);
        let (cx1, cy1) = (((clip.max.x * ppp).round() as usize).min(width), ((clip.max.y * ppp).round() as usize).min(height));
        let texture = textures.get(&mesh.texture_id);
        for tri in mesh.indices.chunks_exact(3) {
            let v = [&mesh.vertices[tri[0] as usize], &mesh.vertices[tri[1] as usize], &mesh.vertices[tri[2] as usize]];
            let pts: [[f32; 2]; 3] = std::array::from_fn(|i| [v[i].pos.x * ppp, v[i].pos.y * ppp]);
            let area = (pts[1][0] - pts[0][0]) * (pts[2][1] - pts[0][1]) - (pts[2][0] - pts[0][0]) * (pts[1][1] - pts[0][1]);
            if area == 0.0 || !area.is_finite() {
                continue;
            }
            let xs = pts.map(|p| p[0]);
            let ys = pts.map(|p| p[1]);
            let bx0 = (xs.iter().cloned().fold(f32::INFINITY, f32::min).floor().max(cx0 as f32)) as usize;
            let by0 = (ys.iter().cloned().fold(f32::INFINITY, f32::min).floor().max(cy0 as f32)) as usize;
            let bx1 = (xs.iter().cloned().fold(f32::NEG_INFINITY, f32::max).ceil().min(cx1 as f32)).max(0.0) as usize;
            let by1 = (ys.iter().cloned().fold(f32::NEG_INFINITY, f32::max).ceil().min(cy1 as f32)).max(0.0) as usize;
            let colors = v.map(|v| color(v.color));
            // Edge (a, b) owns the pixels exactly on it when it is a top or left edge (for this
            // winding), so pixels on an edge two triangles share are drawn once.
            let edge = |a: [f32; 2], b: [f32; 2], x: f32, y: f32| (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]);
            let owns = |a: [f32; 2], b: [f32; 2]| {
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let s = area.signum();
                (dy == 0.0 && dx * s < 0.0) || dy * s > 0.0
            };
            let own = [owns(pts[1], pts[2]), owns(pts[2], pts[0]), owns(pts[0], pts[1])];
            for y in by0..by1 {
                for x in bx0..bx1 {
                    let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                    let w = [edge(pts[1], pts[2], px, py) / area, edge(pts[2], pts[0], px, py) / area, edge(pts[0], pts[1], px, py) / area];
                    if (0..3).any(|i| w[i] < 0.0 || (w[i] == 0.0 && !own[i])) {
                        continue;
                    }
                    let mut src: [f32; 4] = std::array::from_fn(|k| w[0] * colors[0][k] + w[1] * colors[1][k] + w[2] * colors[2][k]);
                    if let Some((image, options)) = texture {
                        let u = w[0] * v[0].uv.x + w[1] * v[1].uv.x + w[2] * v[2].uv.x;
                        let t = w[0] * v[0].uv.y + w[1] * v[1].uv.y + w[2] * v[2].uv.y;
                        let texel = sample(image, options, u, t);
                        src = std::array::from_fn(|k| src[k] * texel[k]);
                    }
                    let dst = &mut out.rgba[y * width + x];
                    *dst = std::array::from_fn(|k| src[k] + dst[k] * (1.0 - src[3]));
                }
            }
        }
    }
    out
}

fn snapshot_path(name: &str, suffix: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots").join(format!("{name}{suffix}.png"))
}

fn write_png(path: &Path, width: usize, height: usize, bytes: &[u8]) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    let mut encoder = png::Encoder::new(file, width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.write_header().and_then(|mut w| w.write_image_data(bytes)).unwrap();
}

fn read_png(path: &Path) -> Option<(usize, usize, Vec<u8>)> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).ok()?));
    let mut reader = decoder.read_info().ok()?;
    let mut buf = vec![0; reader.output_buffer_size()?];
    let info = reader.next_frame(&mut buf).ok()?;
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return None;
    }
    buf.truncate(info.buffer_size());
    Some((info.width as usize, info.height as usize, buf))
}

/// A channel differing by more than this (of 255) marks a pixel as changed.
const CHANNEL_TOLERANCE: u8 = 24;
/// At most this share of the pixels may change (anti-aliased edges, a font hinted differently).
const CHANGED_SHARE: f64 = 0.002;

/// Compare `picture` with tests/snapshots/NAME.png (write it instead with UPDATE_SNAPSHOTS=1).
/// On a mismatch NAME.new.png and NAME.diff.png are written beside it for a look.
pub fn check_snapshot(name: &str, picture: &Picture) {
    let bytes = picture.bytes();
    let path = snapshot_path(name, "");
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        write_png(&path, picture.width, picture.height, &bytes);
        return;
    }
    let Some((w, h, want)) = read_png(&path) else {
        write_png(&snapshot_path(name, ".new"), picture.width, picture.height, &bytes);
        panic!("{} is missing or not RGBA8: look at {name}.new.png and run with UPDATE_SNAPSHOTS=1", path.display());
    };
    assert_eq!((w, h), (picture.width, picture.height), "{name}: size");
    let mut changed = 0usize;
    let mut diff = vec![0u8; bytes.len()];
    for (i, (a, b)) in bytes.chunks_exact(4).zip(want.chunks_exact(4)).enumerate() {
        if a.iter().zip(b).any(|(x, y)| x.abs_diff(*y) > CHANNEL_TOLERANCE) {
            changed += 1;
            diff[4 * i..4 * i + 4].copy_from_slice(&[255, 0, 0, 255]);
        }
    }
    let allowed = (CHANGED_SHARE * (w * h) as f64) as usize;
    if changed > allowed {
        write_png(&snapshot_path(name, ".new"), w, h, &bytes);
        write_png(&snapshot_path(name, ".diff"), w, h, &diff);
        panic!("{name}: {changed} of {} pixels differ from {} (at most {allowed}); see {name}.new.png and {name}.diff.png", w * h, path.display());
    }
}
