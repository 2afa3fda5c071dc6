//! Drawing many boxes and lines cheaply: one untextured mesh per layer instead of one egui shape
//! per item, culling to the visible rectangle, and a density grid that aggregates whatever is
//! smaller than a grid cell. A 200k-primitive trace thus costs at most a few tens of thousands of
//! quads per frame, whatever the zoom.

use egui::{Color32, Mesh, Pos2, Rect, Shape, Vec2, pos2, vec2};

/// Quads and lines without anti-aliasing, appended to one mesh.
#[derive(Default)]
pub struct MeshBuilder {
    pub mesh: Mesh,
    pub quads: usize,
}

impl MeshBuilder {
    pub fn quad(&mut self, corners: [Pos2; 4], color: Color32) {
        let base = self.mesh.vertices.len() as u32;
        for p in corners {
            self.mesh.colored_vertex(p, color);
        }
        self.mesh.add_triangle(base, base + 1, base + 2);
        self.mesh.add_triangle(base, base + 2, base + 3);
        self.quads += 1;
    }

    pub fn rect_filled(&mut self, r: Rect, color: Color32) {
        self.quad([r.left_top(), r.right_top(), r.right_bottom(), r.left_bottom()], color);
    }

    /// A line of `width` pixels from a to b.
    pub fn line(&mut self, a: Pos2, b: Pos2, width: f32, color: Color32) {
        let d = b - a;
        let len = d.length();
        if len < 1e-3 {
            return;
        }
        let n = vec2(-d.y, d.x) * (0.5 * width / len);
        self.quad([a + n, b + n, b - n, a - n], color);
    }

    /// A box outline, at least one pixel on each side so tiny boxes stay visible.
    pub fn rect_outline(&mut self, r: Rect, width: f32, color: Color32) {
        let r = Rect::from_min_max(r.min, r.max.max(r.min + vec2(1.0, 1.0)));
        let w = width.min(r.width() * 0.5).min(r.height() * 0.5).max(0.5);
        self.rect_filled(Rect::from_min_max(r.min, pos2(r.max.x, r.min.y + w)), color);
        self.rect_filled(Rect::from_min_max(pos2(r.min.x, r.max.y - w), r.max), color);
        self.rect_filled(Rect::from_min_max(pos2(r.min.x, r.min.y + w), pos2(r.min.x + w, r.max.y - w)), color);
        self.rect_filled(Rect::from_min_max(pos2(r.max.x - w, r.min.y + w), pos2(r.max.x, r.max.y - w)), color);
    }

    /// An arrow from a to b with a small head at b.
    pub fn arrow(&mut self, a: Pos2, b: Pos2, width: f32, color: Color32) {
        let d = b - a;
        let len = d.length();
        if len < 2.0 {
            return;
        }
        let u = d / len;
        let head = (len * 0.3).min(7.0);
        let n = vec2(-u.y, u.x);
        let base = b - u * head;
        self.line(a, base, width, color);
        let v = self.mesh.vertices.len() as u32;
        self.mesh.colored_vertex(b, color);
        self.mesh.colored_vertex(base + n * head * 0.45, color);
        self.mesh.colored_vertex(base - n * head * 0.45, color);
        self.mesh.add_triangle(v, v + 1, v + 2);
    }

    pub fn triangle(&mut self, a: Pos2, b: Pos2, c: Pos2, color: Color32) {
        let v = self.mesh.vertices.len() as u32;
        for p in [a, b, c] {
            self.mesh.colored_vertex(p, color);
        }
        self.mesh.add_triangle(v, v + 1, v + 2);
    }

    pub fn into_shape(self) -> Shape {
        Shape::mesh(self.mesh)
    }
}

/// Items too small to draw one by one, binned into square cells of the visible rectangle and
/// drawn as one texture (a cell is a texel): the opacity grows with the count, or the colour
/// follows the mean of a value. The cost is bounded by the view's size, not by the item count.
pub struct DensityGrid {
    rect: Rect,
    cell: f32,
    cols: usize,
    rows: usize,
    count: Vec<u32>,
    value: Vec<f32>,
    filled: usize,
}

impl DensityGrid {
    pub fn new(rect: Rect, cell: f32) -> Self {
        let cols = ((rect.width() / cell).ceil() as usize).clamp(1, 4096);
        let rows = ((rect.height() / cell).ceil() as usize).clamp(1, 4096);
        DensityGrid { rect, cell, cols, rows, count: vec![0; cols * rows], value: vec![0.0; cols * rows], filled: 0 }
    }

    pub fn add(&mut self, p: Pos2, value: f32) {
        if !self.rect.contains(p) {
            return;
        }
        let c = (((p.x - self.rect.min.x) / self.cell) as usize).min(self.cols - 1);
        let r = (((p.y - self.rect.min.y) / self.cell) as usize).min(self.rows - 1);
        let i = r * self.cols + c;
        self.filled += usize::from(self.count[i] == 0);
        self.count[i] += 1;
        self.value[i] += value;
    }

    pub fn is_empty(&self) -> bool {
        self.filled == 0
    }

    /// The cells as an image: `color(count, mean value)` for occupied cells, transparent elsewhere.
    pub fn image(&self, color: impl Fn(u32, f32) -> Color32) -> egui::ColorImage {
        let pixels = self
            .count
            .iter()
            .zip(&self.value)
            .map(|(&n, &v)| if n == 0 { Color32::TRANSPARENT } else { color(n, v / n as f32) })
            .collect();
        egui::ColorImage::new([self.cols, self.rows], pixels)
    }

    /// Upload the grid into `texture` (kept between frames and updated in place) and draw it.
    pub fn paint(&self, painter: &egui::Painter, texture: &mut Option<egui::TextureHandle>, name: &str, color: impl Fn(u32, f32) -> Color32) {
        if self.is_empty() {
            return;
        }
        let image = self.image(color);
        let options = egui::TextureOptions::NEAREST;
        match texture {
            Some(t) => t.set(image, options),
            None => *texture = Some(painter.ctx().load_texture(name, image, options)),
        }
        if let Some(t) = texture {
            paint_texture(painter, t, self.rect, self.cell);
        }
    }

    /// Draw the occupied cells as quads (for tests and small grids).
    pub fn draw(&self, out: &mut MeshBuilder, color: impl Fn(u32, f32) -> Color32) {
        for r in 0..self.rows {
            for c in 0..self.cols {
                let n = self.count[r * self.cols + c];
                if n == 0 {
                    continue;
                }
                let min = self.rect.min + vec2(c as f32, r as f32) * self.cell;
                out.rect_filled(Rect::from_min_size(min, Vec2::splat(self.cell)), color(n, self.value[r * self.cols + c] / n as f32));
            }
        }
    }
}

/// Draw a density texture made for `rect` with `cell`-pixel cells (again, from a cache).
pub fn paint_texture(painter: &egui::Painter, texture: &egui::TextureHandle, rect: Rect, cell: f32) {
    let cols = ((rect.width() / cell).ceil()).clamp(1.0, 4096.0);
    let rows = ((rect.height() / cell).ceil()).clamp(1.0, 4096.0);
    let uv = Rect::from_min_max(Pos2::ZERO, pos2(1.0, 1.0));
    painter.image(texture.id(), Rect::from_min_size(rect.min, vec2(cols, rows) * cell), uv, Color32::WHITE);
}

/// A perceptually ordered colour ramp (viridis-like) for t in [0, 1], used for Morton order.
pub fn ramp(t: f32) -> Color32 {
    const STOPS: [[f32; 3]; 5] =
        [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (t as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    let c: Vec<u8> = (0..3).map(|k| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f) as u8).collect();
    Color32::from_rgb(c[0], c[1], c[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_bins_and_culls() {
        let mut g = DensityGrid::new(Rect::from_min_size(Pos2::ZERO, vec2(10.0, 10.0)), 5.0);
        g.add(pos2(1.0, 1.0), 1.0);
        g.add(pos2(2.0, 2.0), 3.0);
        g.add(pos2(20.0, 2.0), 3.0);
        let mut m = MeshBuilder::default();
        g.draw(&mut m, |n, v| {
            assert_eq!((n, v), (2, 2.0));
            Color32::RED
        });
        assert_eq!(m.quads, 1);
        let image = g.image(|n, _| Color32::from_gray(n as u8));
        assert_eq!(image.size, [2, 2]);
        assert_eq!(image.pixels[0], Color32::from_gray(2));
        assert_eq!(image.pixels[1], Color32::TRANSPARENT);
    }

    #[test]
    fn ramp_ends() {
        assert_eq!(ramp(0.0), Color32::from_rgb(68, 1, 84));
        assert_eq!(ramp(1.0), Color32::from_rgb(253, 231, 37));
    }
}
