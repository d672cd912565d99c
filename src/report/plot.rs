//! Shared plotting helpers: the embedded font, atomic PNG output, capsule outlines.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{Error, Result};

/// Font family name every plot uses.
pub const FONT: &str = "sans-serif";

/// Registers the embedded DejaVu Sans once per process.
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is a valid font"));
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans Bold is a valid font"));
    });
}

/// The largest whole font size from `max` down to `min` at which `text` is at most `width`
/// pixels wide in the embedded font (`min` if none is): a long title shrinks instead of being
/// clipped at both ends.
pub fn fitting_font_size(text: &str, width: u32, max: f64, min: f64) -> f64 {
    init_fonts();
    let fits = |size: f64| {
        FontDesc::new(FontFamily::Name(FONT), size, FontStyle::Normal).box_size(text).is_ok_and(|(w, _)| w <= width)
    };
    let mut size = max;
    while size > min && !fits(size) {
        size -= 1.0;
    }
    size.max(min)
}

/// Draws a PNG of `size` pixels with `draw` into a temporary file beside `path`, then renames
/// it into place, so that a reader never sees a half-written plot.
pub fn write_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> std::result::Result<(), String>,
) -> Result<()> {
    init_fonts();
    // The image encoder picks the format from the extension, so the temporary name ends in .png.
    let tmp = crate::io::temporary_sibling(path, ".png");
    let result = (|| {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())
    })();
    result.map_err(|message| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, "cannot draw plot")(std::io::Error::other(message))
    })?;
    crate::io::rename_into_place(&tmp, path)
}

/// Outline of a capsule projected on a plane: the stadium around the segment (a, b) with
/// radius `r`, as a closed polygon.
pub fn stadium(a: (f64, f64), b: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let base = if dx.hypot(dy) > 1e-12 { dy.atan2(dx) } else { 0.0 };
    let n = 16;
    let mut pts = Vec::with_capacity(2 * n + 2);
    for (c, start) in [(b, base - std::f64::consts::FRAC_PI_2), (a, base + std::f64::consts::FRAC_PI_2)] {
        for i in 0..=n {
            let ang = start + std::f64::consts::PI * i as f64 / n as f64;
            pts.push((c.0 + r * ang.cos(), c.1 + r * ang.sin()));
        }
    }
    pts.push(pts[0]);
    pts
}

/// Maps a plotting error to a message.
pub fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}
