//! Small hand-written SVG charts for reports and training curves: line and scatter series on
//! linear or log axes, with a legend. Text is SVG `<text>` in the generic `sans-serif` family,
//! so the files need no fonts and render in any browser.
//!
//! - [`Chart`]: the general chart (`deepwarp eval`'s error against run time and probe
//!   trajectory);
//! - [`training_curve`]: a network's training and validation error per epoch on a log axis,
//!   the picture of paper Fig. 14 (`deepwarp train --plot`).

use deepwarp_learn::train::{EpochRecord, TrainHistory};
use std::fmt::Write as _;

/// Width of the plot area; the legend's column is added to its right.
const PLOT_W: f64 = 450.0;
const H: f64 = 460.0;
const LEFT: f64 = 80.0;
/// The narrowest legend column.
const RIGHT: f64 = 230.0;
/// Approximate advance of one character of 12 px sans-serif, for sizing the legend.
const CHAR_W: f64 = 6.8;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 55.0;

/// Okabe–Ito colour-blind-safe palette, then greys.
const COLOURS: [&str; 10] = [
    "#000000", "#e69f00", "#56b4e9", "#009e73", "#d55e00", "#0072b2", "#cc79a7", "#f0e442",
    "#666666", "#999999",
];

/// An axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic (non-positive values are left out).
    Log,
}

/// The shape of a series' dots ([`Mark::Points`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Marker {
    /// A disc.
    #[default]
    Circle,
    /// A square.
    Square,
    /// A triangle, point up.
    Triangle,
    /// A diamond.
    Diamond,
    /// A plus sign.
    Plus,
}

impl Marker {
    /// Every marker, in the order callers cycle through them.
    pub const ALL: [Marker; 5] = [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::Plus,
    ];

    /// The SVG element of this marker centred at (x, y).
    fn svg(self, x: f64, y: f64, colour: &str, hollow: bool) -> String {
        let paint = if hollow {
            format!("fill=\"white\" stroke=\"{colour}\" stroke-width=\"1.5\"")
        } else {
            format!("fill=\"{colour}\"")
        };
        match self {
            Marker::Circle => format!("<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4\" {paint}/>"),
            Marker::Square => format!(
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"8\" height=\"8\" {paint}/>",
                x - 4.0,
                y - 4.0
            ),
            Marker::Triangle => format!(
                "<polygon points=\"{x:.1},{:.1} {:.1},{:.1} {:.1},{:.1}\" {paint}/>",
                y - 5.0,
                x - 4.5,
                y + 3.5,
                x + 4.5,
                y + 3.5
            ),
            Marker::Diamond => format!(
                "<polygon points=\"{x:.1},{:.1} {:.1},{y:.1} {x:.1},{:.1} {:.1},{y:.1}\" {paint}/>",
                y - 5.0,
                x + 5.0,
                y + 5.0,
                x - 5.0
            ),
            Marker::Plus => format!(
                "<path d=\"M{:.1},{y:.1}H{:.1}M{x:.1},{:.1}V{:.1}\" stroke=\"{colour}\" stroke-width=\"2.5\"/>",
                x - 5.0,
                x + 5.0,
                y - 5.0,
                y + 5.0
            ),
        }
    }
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A polyline.
    Line,
    /// A thick polyline (the reference).
    ThickLine,
    /// A dashed polyline.
    Dashed,
    /// A dotted polyline.
    Dotted,
    /// Dots, each labelled with the series label.
    Points,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) pairs.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub mark: Mark,
    /// Its colour (`#rrggbb`); `None` takes the palette's next one.
    pub colour: Option<String>,
    /// The dots' shape ([`Mark::Points`]).
    pub marker: Marker,
    /// Dots drawn as outlines (white inside) rather than filled.
    pub hollow: bool,
    /// Text written beside each dot ([`Mark::Points`]).
    pub note: Option<String>,
}

impl Series {
    /// A series in the palette's next colour, round filled dots, no note.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, mark: Mark) -> Self {
        Self {
            label: label.into(),
            points,
            mark,
            colour: None,
            marker: Marker::Circle,
            hollow: false,
            note: None,
        }
    }
}

/// A chart: axes, labels and series.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// x scale.
    pub x_scale: Scale,
    /// y scale.
    pub y_scale: Scale,
    /// The series, drawn in order (colours not given cycle through the palette).
    pub series: Vec<Series>,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// An axis: the data range mapped to pixels, with tick positions.
struct Axis {
    scale: Scale,
    lo: f64,
    hi: f64,
}

impl Axis {
    fn new(scale: Scale, values: impl Iterator<Item = f64>) -> Axis {
        let vals: Vec<f64> = values
            .filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0))
            .map(|v| if scale == Scale::Log { v.log10() } else { v })
            .collect();
        let mut lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let mut hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        match scale {
            Scale::Log => {
                lo = lo.floor();
                hi = hi.ceil().max(lo + 1.0);
            }
            Scale::Linear => {
                if hi - lo < 1e-300 {
                    let pad = lo.abs().max(1.0) * 0.5;
                    (lo, hi) = (lo - pad, hi + pad);
                }
                let step = nice_step((hi - lo) / 6.0);
                lo = (lo / step).floor() * step;
                hi = (hi / step).ceil() * step;
            }
        }
        Axis { scale, lo, hi }
    }

    /// Position in [0, 1] of a data value, None if it cannot be drawn.
    fn frac(&self, v: f64) -> Option<f64> {
        let t = match self.scale {
            Scale::Log if v > 0.0 => v.log10(),
            Scale::Log => return None,
            Scale::Linear => v,
        };
        t.is_finite().then(|| (t - self.lo) / (self.hi - self.lo))
    }

    /// (position in [0, 1], label) of each tick.
    fn ticks(&self) -> Vec<(f64, String)> {
        match self.scale {
            Scale::Log => {
                let (a, b) = (self.lo as i32, self.hi as i32);
                (a..=b)
                    .map(|e| (f64::from(e - a) / f64::from(b - a), format!("1e{e}")))
                    .collect()
            }
            Scale::Linear => {
                let step = nice_step((self.hi - self.lo) / 6.0);
                let n = ((self.hi - self.lo) / step).round() as i64;
                (0..=n)
                    .map(|k| {
                        let v = self.lo + k as f64 * step;
                        let v = if v.abs() < step * 1e-9 { 0.0 } else { v };
                        ((v - self.lo) / (self.hi - self.lo), format!("{v}"))
                    })
                    .map(|(f, s)| (f, trim_float(&s)))
                    .collect()
            }
        }
    }
}

fn trim_float(s: &str) -> String {
    match s.parse::<f64>() {
        Ok(v) => {
            let t = format!("{v:.6}");
            let t = t.trim_end_matches('0').trim_end_matches('.').to_string();
            if t == "-0" { "0".into() } else { t }
        }
        Err(_) => s.to_string(),
    }
}

/// 1, 2 or 5 times a power of ten, at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let raw = raw.abs().max(1e-300);
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let k = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    k * p
}

/// Where a 10 px note beside the dot at (x, y) goes: right of it, above or below, then left,
/// stepping further out until it overlaps no note already placed (recorded in `placed`).
fn place_note(placed: &mut Vec<[f64; 4]>, x: f64, y: f64, text: &str) -> (f64, f64) {
    let (w, h) = (CHAR_W * 10.0 / 12.0 * text.chars().count() as f64, 10.0);
    let overlaps = |b: &[f64; 4]| {
        placed
            .iter()
            .any(|p| b[0] < p[2] && p[0] < b[2] && b[1] < p[3] && p[1] < b[3])
    };
    let mut best = (x + 7.0, y - 6.0);
    'search: for step in 0..6 {
        let dy = 11.0 * step as f64;
        for (tx, ty) in [
            (x + 7.0, y - 6.0 - dy),
            (x + 7.0, y + 12.0 + dy),
            (x - 7.0 - w, y - 6.0 - dy),
            (x - 7.0 - w, y + 12.0 + dy),
        ] {
            if !overlaps(&[tx, ty - h, tx + w, ty + 2.0]) {
                best = (tx, ty);
                break 'search;
            }
        }
    }
    placed.push([best.0, best.1 - h, best.0 + w, best.1 + 2.0]);
    best
}

impl Chart {
    /// The SVG text.
    pub fn to_svg(&self) -> String {
        let xs = Axis::new(
            self.x_scale,
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let ys = Axis::new(
            self.y_scale,
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        // The legend column is as wide as its longest label needs.
        let longest = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0);
        let right = RIGHT.max(40.0 + CHAR_W * longest as f64).ceil();
        let (pw, ph) = (PLOT_W, H - TOP - BOTTOM);
        let svg_w = LEFT + pw + right;
        // Notes already written, as boxes (x0, y0, x1, y1), so a new one can avoid them.
        let mut notes: Vec<[f64; 4]> = Vec::new();
        let px = |f: f64| LEFT + f * pw;
        let py = |f: f64| TOP + (1.0 - f) * ph;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{svg_w}\" height=\"{H}\" \
             viewBox=\"0 0 {svg_w} {H}\" font-family=\"sans-serif\" font-size=\"12\">"
        );
        let _ = writeln!(s, "<rect width=\"{svg_w}\" height=\"{H}\" fill=\"white\"/>");
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">{}</text>",
            LEFT + pw / 2.0,
            escape(&self.title)
        );
        for (f, label) in xs.ticks() {
            let x = px(f);
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" y1=\"{TOP}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#e5e5e5\"/>\
                 <text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                TOP + ph,
                TOP + ph + 16.0,
                escape(&label)
            );
        }
        for (f, label) in ys.ticks() {
            let y = py(f);
            let _ = writeln!(
                s,
                "<line x1=\"{LEFT}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#e5e5e5\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                LEFT + pw,
                LEFT - 6.0,
                y + 4.0,
                escape(&label)
            );
        }
        let _ = writeln!(
            s,
            "<rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"black\"/>"
        );
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            LEFT + pw / 2.0,
            H - 12.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            "<text transform=\"translate(18 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            TOP + ph / 2.0,
            escape(&self.y_label)
        );
        for (k, series) in self.series.iter().enumerate() {
            let colour = series
                .colour
                .as_deref()
                .unwrap_or(COLOURS[k % COLOURS.len()]);
            let pts: Vec<(f64, f64)> = series
                .points
                .iter()
                .filter_map(|&(x, y)| Some((px(xs.frac(x)?), py(ys.frac(y)?))))
                .collect();
            match series.mark {
                Mark::Points => {
                    for &(x, y) in &pts {
                        let _ = writeln!(s, "{}", series.marker.svg(x, y, colour, series.hollow));
                        if let Some(note) = &series.note {
                            let (tx, ty) = place_note(&mut notes, x, y, note);
                            let _ = writeln!(
                                s,
                                "<text x=\"{tx:.1}\" y=\"{ty:.1}\" font-size=\"10\" fill=\"{colour}\">{}</text>",
                                escape(note)
                            );
                        }
                    }
                }
                mark => {
                    let (width, dash) = match mark {
                        Mark::ThickLine => (2.5, ""),
                        Mark::Dashed => (1.5, " stroke-dasharray=\"6 3\""),
                        Mark::Dotted => (1.5, " stroke-dasharray=\"2 3\""),
                        _ => (1.5, ""),
                    };
                    let path: Vec<String> =
                        pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
                    let _ = writeln!(
                        s,
                        "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"{width}\"{dash} points=\"{}\"/>",
                        path.join(" ")
                    );
                }
            }
            let ly = TOP + 8.0 + 16.0 * k as f64;
            let lx = LEFT + pw + 12.0;
            match series.mark {
                Mark::Points => {
                    let _ = writeln!(
                        s,
                        "{}",
                        series.marker.svg(lx + 9.0, ly, colour, series.hollow)
                    );
                }
                mark => {
                    let dash = match mark {
                        Mark::Dashed => " stroke-dasharray=\"6 3\"",
                        Mark::Dotted => " stroke-dasharray=\"2 3\"",
                        _ => "",
                    };
                    let _ = writeln!(
                        s,
                        "<line x1=\"{lx:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"{colour}\" stroke-width=\"2.5\"{dash}/>",
                        lx + 18.0
                    );
                }
            }
            let _ = writeln!(
                s,
                "<text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
                lx + 24.0,
                ly + 4.0,
                escape(&series.label)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

/// A network's training curve: the mean squared error of δu on the training and validation
/// sets (log scale) against the epoch, from the error before the first update (epoch 0) on.
pub fn training_curve(history: &TrainHistory) -> Chart {
    let records: Vec<_> = history.initial.iter().chain(&history.epochs).collect();
    let curve = |label: &str, colour: &str, pick: fn(&EpochRecord) -> f64| Series {
        colour: Some(colour.into()),
        ..Series::new(
            label,
            records.iter().map(|r| (r.epoch as f64, pick(r))).collect(),
            Mark::Line,
        )
    };
    Chart {
        title: "training curve".into(),
        x_label: "epoch".into(),
        y_label: "mean squared error of δu".into(),
        x_scale: Scale::Linear,
        y_scale: Scale::Log,
        series: vec![
            curve("training", "#0072b2", |r| r.train.mse),
            curve("validation", "#d55e00", |r| r.validation.mse),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(1.3), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(7.0), 10.0);
        assert!((nice_step(0.013) - 0.02).abs() < 1e-15);
    }

    #[test]
    fn log_axis_covers_whole_decades_and_skips_nonpositive() {
        let a = Axis::new(Scale::Log, [0.003, 0.5, 0.0, -1.0].into_iter());
        assert_eq!((a.lo, a.hi), (-3.0, 0.0));
        assert_eq!(a.frac(0.0), None);
        assert!((a.frac(0.01).unwrap() - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(a.ticks().len(), 4);
    }

    #[test]
    fn svg_has_every_series_and_escapes_labels() {
        let c = Chart {
            title: "a < b".into(),
            x_label: "ms".into(),
            y_label: "error".into(),
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
            series: vec![
                Series::new("truth", vec![(1.0, 0.0), (10.0, 1.0)], Mark::ThickLine),
                Series::new("m&m", vec![(2.0, 0.5)], Mark::Points),
            ],
        };
        let svg = c.to_svg();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert_eq!(svg.matches("<polyline").count(), 1);
        assert!(svg.contains("a &lt; b") && svg.contains("m&amp;m"));
        // One data dot plus one legend dot.
        assert_eq!(svg.matches("<circle").count(), 2);
    }

    #[test]
    fn markers_colours_and_notes() {
        let dot = |marker, hollow| Series {
            colour: Some("#123456".into()),
            marker,
            hollow,
            note: Some("DeepWarp".into()),
            ..Series::new("d", vec![(1.0, 1.0)], Mark::Points)
        };
        let c = Chart {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            series: vec![dot(Marker::Square, false), dot(Marker::Triangle, true)],
        };
        let svg = c.to_svg();
        // Each series: one data marker and one legend marker, in its own colour.
        assert_eq!(svg.matches("width=\"8\" height=\"8\"").count(), 2);
        assert_eq!(svg.matches("<polygon").count(), 2);
        assert_eq!(
            svg.matches("stroke=\"#123456\" stroke-width=\"1.5\"")
                .count(),
            2
        );
        assert_eq!(svg.matches(">DeepWarp<").count(), 2);
    }

    fn record(epoch: usize, train: f64, validation: f64) -> EpochRecord {
        let set = |mse| deepwarp_learn::train::SetError {
            mse,
            relative: mse.sqrt(),
        };
        EpochRecord {
            epoch,
            train: set(train),
            validation: set(validation),
            seconds: 0.0,
            samples_per_second: 0.0,
        }
    }

    #[test]
    fn training_curve_svg_has_both_series_on_a_log_axis() {
        let hist = TrainHistory {
            initial: Some(record(0, 0.3, 0.31)),
            epochs: vec![
                record(1, 0.02, 0.025),
                record(2, 0.008, 0.01),
                record(3, 0.004, 0.006),
            ],
        };
        let svg = training_curve(&hist).to_svg();
        assert!(svg.starts_with("<svg"));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polyline").count(), 2); // the two series
        assert!(svg.contains(">training<") && svg.contains(">validation<"));
        assert!(svg.contains(">1e-"), "decade labels");
        // Each series has one point per epoch plus the initial one.
        for line in svg.lines().filter(|l| l.starts_with("<polyline")) {
            let pts = line.split("points=\"").nth(1).unwrap();
            let pts = pts.split('"').next().unwrap();
            assert_eq!(pts.split_whitespace().count(), 4, "{line}");
        }
    }
}
