//! A small 3-D scene drawn orthographically: faces sorted back to front (painter's algorithm)
//! with two-sided Lambert shading, then segments (lines and arrows), markers and labels on top.

use super::{draw_error, paint, Drawing, Format, Painter, FONT_FAMILY};
use nalgebra::{Point3, Vector3};
use plotters::coord::Shift;
use plotters::prelude::*;

/// An RGBA colour, components in 0..=1.
pub type Rgba = [f64; 4];

/// A group of flat faces with one colour (one link, the object, the cones…).
#[derive(Debug, Clone)]
pub struct Part {
    /// Name (used by the exports).
    pub name: String,
    /// Base colour; alpha < 1 draws translucent.
    pub color: Rgba,
    /// Outline colour of each face, if drawn.
    pub outline: Option<Rgba>,
    /// Convex planar polygons.
    pub faces: Vec<Vec<Point3<f64>>>,
}

impl Part {
    /// A part from a triangle mesh.
    pub fn from_mesh(
        name: &str,
        color: Rgba,
        vertices: &[Point3<f64>],
        triangles: &[[u32; 3]],
    ) -> Part {
        let faces = triangles
            .iter()
            .filter(|t| t.iter().all(|&i| (i as usize) < vertices.len()))
            .map(|t| t.iter().map(|&i| vertices[i as usize]).collect())
            .collect();
        Part { name: name.to_string(), color, outline: None, faces }
    }
}

/// A line segment, optionally with an arrow head at `b`.
#[derive(Debug, Clone)]
pub struct Segment {
    /// Start.
    pub a: Point3<f64>,
    /// End.
    pub b: Point3<f64>,
    /// Colour.
    pub color: Rgba,
    /// Width in pixels.
    pub width: u32,
    /// Draw an arrow head at `b`.
    pub arrow: bool,
    /// A name drawn at `b` in the segment's colour (and the exports' name for it), left out in
    /// a view where the segment is shorter than [`MIN_LABELLED_PIXELS`]: it points at the
    /// viewer, or is tiny, and its name would sit on whatever is drawn at `a`.
    pub label: Option<String>,
}

/// The shortest segment, on screen, whose label is drawn (px).
pub const MIN_LABELLED_PIXELS: f64 = 8.0;

/// A panel's caption is drawn only when its lines take at most this share of the panel's
/// height: below about 400x300 a slice's four lines would cover its drawing.
pub const MAX_CAPTION_SHARE: f64 = 0.4;

/// A text label at a 3-D point (drawn on top).
#[derive(Debug, Clone)]
pub struct Label {
    /// Anchor.
    pub at: Point3<f64>,
    /// Text.
    pub text: String,
    /// Colour.
    pub color: Rgba,
}

/// A dot at a 3-D point (drawn on top).
#[derive(Debug, Clone)]
pub struct Marker {
    /// Centre.
    pub at: Point3<f64>,
    /// Radius in pixels.
    pub radius: u32,
    /// Colour.
    pub color: Rgba,
}

/// Everything one picture shows.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// Shaded faces.
    pub parts: Vec<Part>,
    /// Lines and arrows.
    pub segments: Vec<Segment>,
    /// Dots.
    pub markers: Vec<Marker>,
    /// Texts.
    pub labels: Vec<Label>,
}

/// An orthographic view: `eye` points from the scene towards the viewer, `up` is screen-up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Name (`front`, `side`, `top`, `oblique`).
    pub name: &'static str,
    /// Unit direction towards the viewer.
    pub eye: Vector3<f64>,
    /// Approximate screen-up direction (not parallel to `eye`).
    pub up: Vector3<f64>,
}

impl View {
    /// The fixed views of a grasp: front (from −y), side (from +x), top (from +z), oblique.
    pub fn standard() -> [View; 4] {
        [
            View { name: "front", eye: -Vector3::y(), up: Vector3::z() },
            View { name: "side", eye: Vector3::x(), up: Vector3::z() },
            View { name: "top", eye: Vector3::z(), up: Vector3::y() },
            View::oblique(),
        ]
    }

    /// An oblique view from (+x, −y, +z).
    pub fn oblique() -> View {
        View { name: "oblique", eye: Vector3::new(1.0, -1.3, 0.9).normalize(), up: Vector3::z() }
    }

    /// Screen right, screen up and towards-viewer unit vectors.
    pub fn basis(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let e = self.eye.try_normalize(1e-12).unwrap_or_else(Vector3::z);
        let r = self.up.cross(&e).try_normalize(1e-12).unwrap_or_else(|| {
            let alt = if e.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
            alt.cross(&e).normalize()
        });
        let u = e.cross(&r);
        (r, u, e)
    }
}

fn rgba(c: Rgba) -> RGBAColor {
    let b = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBAColor(b(c[0]), b(c[1]), b(c[2]), c[3].clamp(0.0, 1.0))
}

impl Scene {
    /// Every point of the scene (for fitting the view).
    fn points(&self) -> impl Iterator<Item = &Point3<f64>> {
        self.parts
            .iter()
            .flat_map(|p| p.faces.iter().flatten())
            .chain(self.segments.iter().flat_map(|s| [&s.a, &s.b]))
            .chain(self.markers.iter().map(|m| &m.at))
            .chain(self.labels.iter().map(|l| &l.at))
    }

    /// Draws the scene into `area` in `view`, with an optional title and caption lines at the
    /// bottom left (on a canvas of [`paint`], which provides the font), its text, lines and
    /// marks `scale` times their size at 800x600 ([`super::pixel_scale`]).
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        view: &View,
        title: &str,
        caption: &[String],
        scale: f64,
    ) -> Result<(), String> {
        let (w, h) = area.dim_in_pixel();
        let px = |v: f64| v * scale;
        let pxi = |v: f64| (v * scale).round() as i32;
        let font = |size: f64| (FONT_FAMILY, px(size)).into_font();
        let (r, u, e) = view.basis();
        let title_h = if title.is_empty() { 0.0 } else { px(26.0) };
        let max_chars = ((w as f64 - px(20.0)) / px(8.0)).max(10.0) as usize;
        let mut caption: Vec<String> = caption.iter().flat_map(|l| wrap(l, max_chars)).collect();
        // A caption taller than [`MAX_CAPTION_SHARE`] of the area (a thumbnail) is left out:
        // it would cover the drawing and run off the edge.
        if px(16.0) * caption.len() as f64 > MAX_CAPTION_SHARE * h as f64 {
            caption.clear();
        }
        let caption = caption.as_slice();
        let caption_h = px(16.0) * caption.len() as f64;
        // Fit the projected bounds into the area, keeping the aspect ratio.
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in self.points() {
            let v = p.coords;
            let (x, y) = (v.dot(&r), v.dot(&u));
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
        }
        let margin = px(24.0);
        // Wider at the sides: labels extend to the right of their anchors.
        let avail_w = (w as f64 - 4.0 * margin).max(1.0);
        let avail_h = (h as f64 - 2.0 * margin - title_h - caption_h).max(1.0);
        let span_x = (x1 - x0).max(1e-12);
        let span_y = (y1 - y0).max(1e-12);
        let zoom = (avail_w / span_x).min(avail_h / span_y);
        let cx = 0.5 * (x0 + x1);
        let cy = 0.5 * (y0 + y1);
        let ox = w as f64 / 2.0;
        let oy = title_h + margin + avail_h / 2.0;
        let to_screen = |p: &Point3<f64>| -> (i32, i32) {
            let v = p.coords;
            let x = ox + (v.dot(&r) - cx) * zoom;
            let y = oy - (v.dot(&u) - cy) * zoom;
            (x.round().clamp(-1e6, 1e6) as i32, y.round().clamp(-1e6, 1e6) as i32)
        };
        // Faces back to front.
        let light = (e + 0.4 * u + 0.3 * r).normalize();
        let mut faces: Vec<(f64, &Part, &Vec<Point3<f64>>)> = Vec::new();
        for part in &self.parts {
            for f in &part.faces {
                if f.len() < 3 {
                    continue;
                }
                let depth = f.iter().map(|p| p.coords.dot(&e)).sum::<f64>() / f.len() as f64;
                if depth.is_finite() {
                    faces.push((depth, part, f));
                }
            }
        }
        faces.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, part, f) in faces {
            let mut n = Vector3::zeros();
            for k in 1..f.len() - 1 {
                n += (f[k] - f[0]).cross(&(f[k + 1] - f[0]));
            }
            let lambert = n.try_normalize(1e-300).map(|n| n.dot(&light).abs()).unwrap_or(0.5);
            let shade = 0.45 + 0.55 * lambert;
            let c = part.color;
            let color = [c[0] * shade, c[1] * shade, c[2] * shade, c[3]];
            let pts: Vec<(i32, i32)> = f.iter().map(to_screen).collect();
            area.draw(&Polygon::new(pts.clone(), rgba(color).filled())).map_err(draw_error)?;
            if let Some(o) = part.outline {
                let mut closed = pts;
                closed.push(closed[0]);
                area.draw(&PathElement::new(closed, rgba(o).stroke_width(pxi(1.0).max(1) as u32)))
                    .map_err(draw_error)?;
            }
        }
        for s in &self.segments {
            let (a, b) = (to_screen(&s.a), to_screen(&s.b));
            let style = rgba(s.color).stroke_width(pxi(s.width.max(1) as f64).max(1) as u32);
            area.draw(&PathElement::new(vec![a, b], style)).map_err(draw_error)?;
            let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
            let len = (dx * dx + dy * dy).sqrt();
            if let Some(text) = s.label.as_ref().filter(|_| len >= px(MIN_LABELLED_PIXELS)) {
                let colour = rgba(s.color);
                let style = TextStyle::from(font(14.0)).color(&colour);
                area.draw(&Text::new(text.clone(), (b.0 + pxi(4.0), b.1 - pxi(14.0)), style))
                    .map_err(draw_error)?;
            }
            if s.arrow && len > px(4.0) {
                let head = (len * 0.3).min(px(12.0));
                let (ux, uy) = (dx / len, dy / len);
                for side in [-1.0, 1.0] {
                    let hx = b.0 as f64 - head * (ux + 0.5 * side * -uy);
                    let hy = b.1 as f64 - head * (uy + 0.5 * side * ux);
                    area.draw(&PathElement::new(
                        vec![b, (hx.round() as i32, hy.round() as i32)],
                        style,
                    ))
                    .map_err(draw_error)?;
                }
            }
        }
        for m in &self.markers {
            let radius = pxi(m.radius as f64).max(1) as u32;
            area.draw(&Circle::new(to_screen(&m.at), radius, rgba(m.color).filled()))
                .map_err(draw_error)?;
        }
        for l in &self.labels {
            let (x, y) = to_screen(&l.at);
            let colour = rgba(l.color);
            let style = TextStyle::from(font(14.0)).color(&colour);
            area.draw(&Text::new(l.text.clone(), (x + pxi(4.0), y - pxi(14.0)), style))
                .map_err(draw_error)?;
        }
        let black = TextStyle::from(font(18.0)).color(&BLACK);
        if !title.is_empty() {
            area.draw(&Text::new(title.to_string(), (pxi(10.0), pxi(6.0)), black))
                .map_err(draw_error)?;
        }
        let small = TextStyle::from(font(13.0)).color(&RGBColor(40, 40, 40));
        for (i, line) in caption.iter().enumerate() {
            let y = h as f64 - caption_h - px(6.0) + px(16.0) * i as f64;
            area.draw(&Text::new(line.clone(), (pxi(10.0), y as i32), small.clone()))
                .map_err(draw_error)?;
        }
        Ok(())
    }
}

/// Splits `line` at spaces into pieces of at most `max` characters (longer words stay whole).
pub fn wrap(line: &str, max: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for word in line.split(' ') {
        if !cur.is_empty() && cur.chars().count() + 1 + word.chars().count() > max {
            out.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(word);
    }
    out.push(cur);
    out
}

/// One panel of [`render_panels`]: a scene, its view, title and caption lines.
pub type Panel<'a> = (&'a Scene, View, String, Vec<String>);

/// Panels laid out on a grid of `cols` columns.
struct Panels<'a, 'b> {
    cols: usize,
    panels: &'b [Panel<'a>],
}

impl Painter for Panels<'_, '_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let cols = self.cols.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let areas = root.split_evenly((rows, cols));
        let scale = super::pixel_scale(root.dim_in_pixel());
        for (area, (scene, view, title, caption)) in areas.iter().zip(self.panels) {
            scene.draw(area, view, title, caption, scale)?;
        }
        Ok(())
    }
}

/// Draws `panels` into one `size` picture in `format`: one panel fills it, more are laid out on
/// a grid of `cols` columns.
pub fn render_panels(
    size: (u32, u32),
    format: Format,
    cols: usize,
    panels: &[Panel<'_>],
) -> Result<Drawing, String> {
    paint(size, format, &Panels { cols, panels })
}

/// A triangulated sphere (latitude–longitude), as faces.
pub fn sphere_faces(
    centre: Point3<f64>,
    radius: f64,
    rings: usize,
    sectors: usize,
) -> Vec<Vec<Point3<f64>>> {
    let rings = rings.max(2);
    let sectors = sectors.max(3);
    let at = |i: usize, j: usize| {
        let th = std::f64::consts::PI * i as f64 / rings as f64;
        let ph = 2.0 * std::f64::consts::PI * j as f64 / sectors as f64;
        centre + radius * Vector3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos())
    };
    let mut faces = Vec::new();
    for i in 0..rings {
        for j in 0..sectors {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            if i == 0 {
                faces.push(vec![q[0], q[1], q[2]]);
            } else if i == rings - 1 {
                faces.push(vec![q[0], q[1], q[3]]);
            } else {
                faces.push(q.to_vec());
            }
        }
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_keeps_words_and_limits_lines() {
        assert_eq!(wrap("a bb ccc dddd", 6), ["a bb", "ccc", "dddd"]);
        assert_eq!(wrap("", 5), [""]);
        assert_eq!(wrap("longword x", 3), ["longword", "x"]);
    }
}
