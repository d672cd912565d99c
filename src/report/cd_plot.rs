//! The critical-difference diagram of a leaderboard (Demšar 2006, Fig. 1): the mean ranks on
//! an axis from 1 (best, left) to k, the Nemenyi critical difference as a bar, and a thick line
//! under every group of approaches whose mean ranks lie within it of each other.

use std::path::Path;

use plotters::prelude::*;

use super::plot::{err, write_png, FONT};
use crate::error::Result;

/// One approach on the diagram.
pub struct CdEntry {
    /// Its label.
    pub label: String,
    /// Its mean rank (1 = best).
    pub mean_rank: f64,
    /// Whether it passed the safety gate (an unsafe one is drawn red and marked).
    pub safe: bool,
}

/// The groups of `ranks` (sorted ascending) not told apart at `cd`: maximal runs i..=j with
/// `ranks[j] − ranks[i] < cd`, of two or more, none inside another.
pub fn cd_groups(ranks: &[f64], cd: f64) -> Vec<(usize, usize)> {
    let mut groups: Vec<(usize, usize)> = Vec::new();
    for i in 0..ranks.len() {
        let mut j = i;
        while j + 1 < ranks.len() && ranks[j + 1] - ranks[i] < cd {
            j += 1;
        }
        if j > i && groups.last().is_none_or(|&(_, last)| j > last) {
            groups.push((i, j));
        }
    }
    groups
}

/// The title's size [px] and the smallest a title is shrunk to so that it fits the image.
const TITLE_PX: u32 = 18;
const TITLE_MIN_PX: u32 = 10;

/// The width \[px\] of `title` in the figures' font at `size` px (plotters' own estimate, the one
/// it lays the text out by).
pub fn title_width(title: &str, size: u32) -> u32 {
    super::plot::init_fonts();
    let mut buffer = vec![0u8; 3];
    let area = BitMapBackend::with_buffer(&mut buffer, (1, 1)).into_drawing_area();
    area.estimate_text_size(title, &(FONT, size).into_font().into_text_style(&area)).map_or(u32::MAX, |(w, _)| w)
}

/// The largest title size, from 18 px down to 10 px, at which `title` fits in `max_width` px
/// (10 px if none does): a leaderboard's title names the blocks and the test, and at 18 px it
/// ran past the image's right edge.
pub fn fitted_title_size(title: &str, max_width: u32) -> u32 {
    fitted_size(title, max_width, TITLE_PX)
}

/// The largest size from `size` px down to 10 px at which `text` fits in `max_width` px (10 px
/// if none does).
pub fn fitted_size(text: &str, max_width: u32, size: u32) -> u32 {
    (TITLE_MIN_PX..=size.max(TITLE_MIN_PX)).rev().find(|&s| title_width(text, s) <= max_width).unwrap_or(TITLE_MIN_PX)
}

/// `label` cut to fit `max_width` px at `size` px, ending in "…" when cut ("…" alone when not
/// even one character fits).
pub fn fitted_label(label: &str, max_width: u32, size: u32) -> String {
    if title_width(label, size) <= max_width {
        return label.to_string();
    }
    let chars: Vec<char> = label.chars().collect();
    (1..chars.len())
        .rev()
        .map(|n| chars[..n].iter().collect::<String>() + "…")
        .find(|t| title_width(t, size) <= max_width)
        .unwrap_or_else(|| "…".into())
}

/// Draws the diagram of `entries` (any order) with k = `entries.len()` and critical
/// difference `cd` into `path`.
pub fn draw_cd_diagram(path: &Path, title: &str, entries: &[CdEntry], cd: f64) -> Result<()> {
    let mut sorted: Vec<&CdEntry> = entries.iter().collect();
    sorted.sort_by(|a, b| a.mean_rank.total_cmp(&b.mean_rank));
    let k = sorted.len().max(2);
    let half = sorted.len().div_ceil(2);
    let (width, left, right) = (1000i32, 300i32, 700i32);
    let axis_y = 90i32;
    let rows = half.max(sorted.len() - half) as i32;
    let height = (axis_y + 70 + 30 * rows + 20) as u32;
    let x_of = |r: f64| left + ((r - 1.0) / (k - 1) as f64 * (right - left) as f64).round() as i32;
    let ranks: Vec<f64> = sorted.iter().map(|e| e.mean_rank).collect();
    write_png(path, (width as u32, height), |root| {
        let text = |s: String, at: (i32, i32), size: u32, colour: RGBColor| {
            root.draw(&Text::new(s, at, (FONT, size).into_font().color(&colour)))
        };
        let title_px = fitted_title_size(title, (width - 24) as u32);
        text(title.to_string(), (12, 8), title_px, BLACK).map_err(err)?;
        // Axis, ticks 1..k (1 on the left: best).
        root.draw(&PathElement::new(vec![(left, axis_y), (right, axis_y)], BLACK.stroke_width(2))).map_err(err)?;
        for r in 1..=k {
            let x = x_of(r as f64);
            root.draw(&PathElement::new(vec![(x, axis_y - 8), (x, axis_y)], BLACK.stroke_width(2))).map_err(err)?;
            text(r.to_string(), (x - 4, axis_y - 28), 15, BLACK).map_err(err)?;
        }
        // The critical difference, from rank 1.
        let (c0, c1) = (x_of(1.0), x_of(1.0 + cd));
        root.draw(&PathElement::new(vec![(c0, 50), (c1, 50)], BLACK.stroke_width(3))).map_err(err)?;
        for x in [c0, c1] {
            root.draw(&PathElement::new(vec![(x, 44), (x, 56)], BLACK.stroke_width(2))).map_err(err)?;
        }
        text(format!("CD = {cd:.3}"), (c1 + 8, 42), 15, BLACK).map_err(err)?;
        // Groups not told apart: thick lines just below the axis, one row each.
        for (g, (i, j)) in cd_groups(&ranks, cd).into_iter().enumerate() {
            let y = axis_y + 14 + 8 * g as i32;
            let (x0, x1) = (x_of(ranks[i]) - 4, x_of(ranks[j]) + 4);
            root.draw(&PathElement::new(vec![(x0, y), (x1, y)], BLACK.stroke_width(4))).map_err(err)?;
        }
        // Each approach: a leader from its rank down to its row and out to its label.
        for (n, e) in sorted.iter().enumerate() {
            let colour = if e.safe { BLACK } else { RED };
            let x = x_of(e.mean_rank);
            let (row, on_left) = if n < half { (n as i32, true) } else { ((sorted.len() - 1 - n) as i32, false) };
            let y = axis_y + 60 + 30 * row;
            let end = if on_left { left - 20 } else { right + 20 };
            root.draw(&PathElement::new(vec![(x, axis_y), (x, y), (end, y)], colour.stroke_width(1))).map_err(err)?;
            let label = format!("{} ({:.3}){}", e.label, e.mean_rank, if e.safe { "" } else { ", unsafe" });
            let width_px = 8 * label.chars().count() as i32;
            let at = if on_left { (end - 6 - width_px, y - 9) } else { (end + 6, y - 9) };
            text(label, at, 15, colour).map_err(err)?;
        }
        Ok(())
    })
}
