//! Small hand-written SVG charts for reports: line and scatter series on linear or log axes,
//! with a legend. Text is SVG `<text>` in the generic `sans-serif` family, so the files need no
//! fonts and render in any browser.

use std::fmt::Write as _;

const W: f64 = 760.0;
const H: f64 = 460.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 230.0;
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

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A polyline.
    Line,
    /// A thick polyline (the reference).
    ThickLine,
    /// A dashed polyline.
    Dashed,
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
    /// The series, drawn in order (colours cycle).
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
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let px = |f: f64| LEFT + f * pw;
        let py = |f: f64| TOP + (1.0 - f) * ph;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" \
             viewBox=\"0 0 {W} {H}\" font-family=\"sans-serif\" font-size=\"12\">"
        );
        let _ = writeln!(s, "<rect width=\"{W}\" height=\"{H}\" fill=\"white\"/>");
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
            let colour = COLOURS[k % COLOURS.len()];
            let pts: Vec<(f64, f64)> = series
                .points
                .iter()
                .filter_map(|&(x, y)| Some((px(xs.frac(x)?), py(ys.frac(y)?))))
                .collect();
            match series.mark {
                Mark::Points => {
                    for (x, y) in &pts {
                        let _ = writeln!(
                            s,
                            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4\" fill=\"{colour}\"/>"
                        );
                    }
                }
                mark => {
                    let (width, dash) = match mark {
                        Mark::ThickLine => (2.5, ""),
                        Mark::Dashed => (1.5, " stroke-dasharray=\"6 3\""),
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
                        "<circle cx=\"{:.1}\" cy=\"{ly:.1}\" r=\"4\" fill=\"{colour}\"/>",
                        lx + 9.0
                    );
                }
                _ => {
                    let _ = writeln!(
                        s,
                        "<line x1=\"{lx:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"{colour}\" stroke-width=\"2.5\"/>",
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
                Series {
                    label: "truth".into(),
                    points: vec![(1.0, 0.0), (10.0, 1.0)],
                    mark: Mark::ThickLine,
                },
                Series {
                    label: "m&m".into(),
                    points: vec![(2.0, 0.5)],
                    mark: Mark::Points,
                },
            ],
        };
        let svg = c.to_svg();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert_eq!(svg.matches("<polyline").count(), 1);
        assert!(svg.contains("a &lt; b") && svg.contains("m&amp;m"));
        // One data dot plus one legend dot.
        assert_eq!(svg.matches("<circle").count(), 2);
    }
}
