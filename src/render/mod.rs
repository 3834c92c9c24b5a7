//! Pictures and 3-D exports of grasps, hull slices and quality surfaces.
//!
//! Every picture is drawn once, through plotters, in either [`Format`]: PNG (plotters' bitmap
//! backend into an in-memory RGB buffer, saved through the `image` crate) or SVG (plotters' SVG
//! backend: polygons, lines and text elements, for figures that scale). The layout's text uses
//! the DejaVu Sans Mono font embedded in the binary (`assets/fonts/`), so no system font library
//! is needed at build or run time; an SVG names the font family and leaves it to the viewer.
//!
//! - [`scene`]: a small 3-D scene (faces, segments, labels) drawn orthographically with the
//!   painter's algorithm and Lambert shading;
//! - [`grasp`]: the grasp scene (object, hand links, contacts with friction cones, worst
//!   wrench, axes) and its fixed views;
//! - [`slices`]: the four hull slices with their ε balls;
//! - [`surface`]: the quality surface from `grasp-opt grid --csv` output;
//! - [`export`]: the scene as binary glTF (.glb) and Wavefront OBJ.

pub mod export;
pub mod grasp;
pub mod scene;
pub mod slices;
pub mod surface;

use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};
use plotters::style::WHITE;
use std::path::Path;
use std::sync::Once;

/// The embedded font (DejaVu Sans Mono; licence in `assets/fonts/DejaVu-LICENSE.txt`).
pub const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSansMono.ttf");

/// The font family name the pictures use.
pub const FONT_FAMILY: &str = "monospace";

/// The largest picture side accepted (pixels).
pub const MAX_SIDE: u32 = 8192;

/// The smallest picture side accepted (pixels).
pub const MIN_SIDE: u32 = 64;

static FONT_ONCE: Once = Once::new();

/// Registers the embedded font with plotters (once per process; [`paint`] does it).
fn register_font() {
    FONT_ONCE.call_once(|| {
        // The font is embedded and known to parse; a failure would only lose the text.
        let _ =
            plotters::style::register_font(FONT_FAMILY, plotters::style::FontStyle::Normal, FONT);
    });
}

/// An RGB picture: `width × height` pixels, 3 bytes each, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The RGB bytes.
    pub rgb: Vec<u8>,
}

impl Picture {
    /// A white picture.
    pub fn new(width: u32, height: u32) -> Picture {
        Picture { width, height, rgb: vec![255; width as usize * height as usize * 3] }
    }

    /// Saves the picture as PNG.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        image::save_buffer_with_format(
            path,
            &self.rgb,
            self.width,
            self.height,
            image::ColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| match e {
            image::ImageError::IoError(io) => Error::write(path, io),
            other => Error::write(path, std::io::Error::other(other.to_string())),
        })
    }
}

/// The format of the pictures `render` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// PNG pixels.
    #[default]
    Png,
    /// SVG vectors (scalable, editable; text stays text).
    Svg,
}

impl Format {
    /// The file extension (without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// A finished picture in one of the [`Format`]s.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Drawing {
    /// PNG: the pixels.
    Png(Picture),
    /// SVG: the document.
    Svg(String),
}

impl Drawing {
    /// Saves the picture to `path` in its format.
    pub fn save(&self, path: &Path) -> Result<()> {
        match self {
            Drawing::Png(pic) => pic.save_png(path),
            Drawing::Svg(text) => std::fs::write(path, text).map_err(|e| Error::write(path, e)),
        }
    }
}

/// Something drawn onto a white canvas, whatever the backend (see [`paint`]).
pub trait Painter {
    /// Draws onto `root`, which is already white.
    fn paint<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>;
}

/// Draws `painter` on a white canvas of `size` pixels in `format`.
pub fn paint(
    size: (u32, u32),
    format: Format,
    painter: &impl Painter,
) -> std::result::Result<Drawing, String> {
    fn on<DB: DrawingBackend>(
        root: DrawingArea<DB, Shift>,
        painter: &impl Painter,
    ) -> std::result::Result<(), String> {
        root.fill(&WHITE).map_err(draw_error)?;
        painter.paint(&root)?;
        root.present().map_err(draw_error)
    }
    register_font();
    match format {
        Format::Png => {
            let mut pic = Picture::new(size.0, size.1);
            on(BitMapBackend::with_buffer(&mut pic.rgb, size).into_drawing_area(), painter)?;
            Ok(Drawing::Png(pic))
        }
        Format::Svg => {
            let mut text = String::new();
            on(SVGBackend::with_string(&mut text, size).into_drawing_area(), painter)?;
            Ok(Drawing::Svg(text))
        }
    }
}

/// How much text, lines and marks grow with the canvas, so that a picture reads alike at any
/// `--size`: 1 at the default 800x600, otherwise the smaller of the canvas's two ratios to it,
/// kept within 0.5 (400x300; below that the text overprints) and 8.
pub fn pixel_scale(canvas: (u32, u32)) -> f64 {
    (canvas.0 as f64 / 800.0).min(canvas.1 as f64 / 600.0).clamp(0.5, 8.0)
}

/// Parses a `WxH` size (`800x600`), each side within [`MIN_SIDE`]..=[`MAX_SIDE`].
pub fn parse_size(text: &str) -> Result<(u32, u32)> {
    let bad =
        || Error::Flag(format!("--size: expected WIDTHxHEIGHT such as 800x600, found `{text}`"));
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    // Wide enough that a side too long for a picture gets the range message, not `bad`.
    let w: u128 = w.trim().parse().map_err(|_| bad())?;
    let h: u128 = h.trim().parse().map_err(|_| bad())?;
    let side = |s: u128| u32::try_from(s).ok().filter(|s| (MIN_SIDE..=MAX_SIDE).contains(s));
    match (side(w), side(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(Error::Flag(format!(
            "--size: each side must be {MIN_SIDE} to {MAX_SIDE} pixels, found {w}x{h}"
        ))),
    }
}

/// A drawing failure inside plotters, as a message (it only happens on a backend bug).
pub(crate) fn draw_error<E: std::fmt::Display>(e: E) -> String {
    format!("drawing failed: {e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_reject() {
        assert_eq!(parse_size("800x600").ok(), Some((800, 600)));
        assert_eq!(parse_size("640X480").ok(), Some((640, 480)));
        for bad in ["800", "x600", "0x10", "99999x10", "axb", ""] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
        let huge = parse_size("99999999999x600").unwrap_err().to_string();
        assert!(
            huge.contains("each side must be 64 to 8192 pixels, found 99999999999x600"),
            "{huge}"
        );
    }
}
