//! The training curve as a hand-written SVG: mean squared error (log scale) against epoch, one
//! polyline for the training set and one for validation — the picture of paper Fig. 14.
//!
//! Text is SVG `<text>` in a generic `sans-serif` family, so the file needs no font files and
//! renders in any browser or viewer.

use std::fmt::Write as _;
use std::path::Path;

use super::TrainHistory;

const W: f64 = 640.0;
const H: f64 = 400.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 50.0;

/// Writes the history as an SVG file.
///
/// # Errors
/// The file cannot be written.
pub fn plot_history_svg(history: &TrainHistory, path: &Path) -> std::io::Result<()> {
    std::fs::write(path, history_svg(history))
}

/// The SVG text of [`plot_history_svg`].
pub fn history_svg(history: &TrainHistory) -> String {
    let records: Vec<_> = history.initial.iter().chain(&history.epochs).collect();
    let train: Vec<(f64, f64)> = records
        .iter()
        .map(|r| (r.epoch as f64, r.train.mse))
        .collect();
    let val: Vec<(f64, f64)> = records
        .iter()
        .map(|r| (r.epoch as f64, r.validation.mse))
        .collect();
    let positive = || {
        train
            .iter()
            .chain(&val)
            .map(|p| p.1)
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let lo = positive().fold(f64::INFINITY, f64::min);
    let hi = positive().fold(0.0, f64::max);
    let (d_lo, d_hi) = if lo.is_finite() && hi > 0.0 {
        let a = lo.log10().floor();
        let b = hi.log10().ceil();
        (a, if b > a { b } else { a + 1.0 })
    } else {
        (-1.0, 0.0)
    };
    let x_max = records.last().map_or(1.0, |r| r.epoch as f64).max(1.0);
    let x_min = records
        .first()
        .map_or(0.0, |r| r.epoch as f64)
        .min(x_max - 1.0);
    let pw = W - LEFT - RIGHT;
    let ph = H - TOP - BOTTOM;
    let sx = |x: f64| LEFT + (x - x_min) / (x_max - x_min) * pw;
    let sy = |v: f64| TOP + (d_hi - v.log10()) / (d_hi - d_lo) * ph;

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    // Decade grid and labels.
    let mut d = d_lo;
    while d <= d_hi + 0.5 {
        let y = sy(10f64.powf(d));
        let _ = writeln!(
            s,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/>"##,
            W - RIGHT
        );
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="end">1e{}</text>"#,
            LEFT - 6.0,
            y + 4.0,
            d as i64
        );
        d += 1.0;
    }
    // Epoch ticks: every epoch up to 20, else about ten.
    let span = (x_max - x_min).round() as usize;
    let step = if span <= 20 { 1 } else { span.div_ceil(10) };
    let mut e = x_min.round() as usize;
    while e as f64 <= x_max + 0.5 {
        let x = sx(e as f64);
        let _ = writeln!(
            s,
            r#"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="black"/>"#,
            H - BOTTOM,
            H - BOTTOM + 5.0
        );
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{e}</text>"#,
            H - BOTTOM + 18.0
        );
        e += step;
    }
    // Axes and titles.
    let _ = writeln!(
        s,
        r#"<polyline points="{LEFT},{TOP} {LEFT},{:.1} {:.1},{:.1}" fill="none" stroke="black"/>"#,
        H - BOTTOM,
        W - RIGHT,
        H - BOTTOM
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">epoch</text>"#,
        LEFT + pw / 2.0,
        H - 12.0
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">mean squared error of δu</text>"#,
        TOP + ph / 2.0,
        TOP + ph / 2.0
    );
    for (pts, colour, label, row) in [
        (&train, "#1f77b4", "training", 0.0),
        (&val, "#d62728", "validation", 1.0),
    ] {
        let coords: Vec<String> = pts
            .iter()
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .map(|&(x, v)| format!("{:.1},{:.1}", sx(x), sy(v)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
            coords.join(" ")
        );
        let ly = TOP + 12.0 + 18.0 * row;
        let lx = W - RIGHT - 130.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{colour}" stroke-width="2"/><text x="{:.1}" y="{:.1}">{label}</text>"#,
            lx + 24.0,
            lx + 30.0,
            ly + 4.0
        );
    }
    s.push_str("</svg>\n");
    s
}
