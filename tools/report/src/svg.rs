//! A small SVG plot writer: figures of one or more panels, each with axes, "nice" ticks, axis
//! labels, a title, a legend, and any number of line, dashed-line or scatter series. Shared by
//! `lfdctl` commands that plot (learn, sim, stats, ...).
//!
//! ```no_run
//! use lfd_report::svg::{Figure, Panel};
//!
//! let mut fig = Figure::new("Demonstrations", 2);
//! let mut p = Panel::new("x axis", "t (s)", "x (m)");
//! p.line("demo 1", vec![(0.0, 0.1), (1.0, 0.2)], 0);
//! fig.panels.push(p);
//! fig.save(std::path::Path::new("out.svg"))?;
//! # Ok::<(), lfd_report::Error>(())
//! ```

use std::fmt::Write as _;
use std::path::Path;

use crate::error::Error;
use crate::escape;

/// Colour cycle (colour-blind friendly, Okabe–Ito) indexed by a series' `color` number.
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000",
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid polyline.
    Line,
    /// Dashed polyline.
    Dashed,
    /// One dot per point.
    Scatter,
}

/// One data series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (empty: not listed in the legend).
    pub label: String,
    /// (x, y) points in data units; non-finite points are skipped (and break lines).
    pub points: Vec<(f64, f64)>,
    /// Index into [`PALETTE`] (wraps).
    pub color: usize,
    /// Drawing style.
    pub style: Style,
    /// Line width or dot radius in pixels.
    pub width: f64,
    /// Opacity in [0, 1].
    pub opacity: f64,
}

/// One plot: axes, ticks, labels, legend and series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Title above the plot area.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// Series in drawing order.
    pub series: Vec<Series>,
    /// Fixed x range (default: the data's range).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (default: the data's range with a 5 % margin).
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// An empty panel.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Default::default()
        }
    }

    /// Adds a solid line.
    pub fn line(&mut self, label: &str, points: Vec<(f64, f64)>, color: usize) -> &mut Series {
        self.push(label, points, color, Style::Line, 1.5)
    }

    /// Adds a dashed line.
    pub fn dashed(&mut self, label: &str, points: Vec<(f64, f64)>, color: usize) -> &mut Series {
        self.push(label, points, color, Style::Dashed, 1.5)
    }

    /// Adds a scatter series.
    pub fn scatter(&mut self, label: &str, points: Vec<(f64, f64)>, color: usize) -> &mut Series {
        self.push(label, points, color, Style::Scatter, 1.6)
    }

    fn push(
        &mut self,
        label: &str,
        points: Vec<(f64, f64)>,
        color: usize,
        style: Style,
        width: f64,
    ) -> &mut Series {
        self.series.push(Series {
            label: label.into(),
            points,
            color,
            style,
            width,
            opacity: 1.0,
        });
        self.series.last_mut().expect("just pushed")
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let pts = || {
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| p.0.is_finite() && p.1.is_finite())
        };
        let span = |it: &mut dyn Iterator<Item = f64>| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in it {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !lo.is_finite() {
                (0.0, 1.0)
            } else if hi - lo < 1e-12 * (1.0 + lo.abs()) {
                (
                    lo - 0.5 * (1.0 + lo.abs()) * 1e-3,
                    hi + 0.5 * (1.0 + hi.abs()) * 1e-3,
                )
            } else {
                (lo, hi)
            }
        };
        let xr = self
            .x_range
            .unwrap_or_else(|| span(&mut pts().map(|p| p.0)));
        let yr = self.y_range.unwrap_or_else(|| {
            let (lo, hi) = span(&mut pts().map(|p| p.1));
            let m = 0.05 * (hi - lo);
            (lo - m, hi + m)
        });
        (xr, yr)
    }
}

/// Tick positions covering [lo, hi] at a 1/2/5 × 10^k step, about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let n = n.max(2) as f64;
    let mag = 10f64.powf(((hi - lo) / n).log10().floor());
    // The 1/2/5 step whose tick count is closest to n (ties: the larger step).
    let count = |st: f64| ((hi / st).floor() - (lo / st).ceil() + 1.0).max(0.0);
    let step = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .min_by(|a, b| {
            (count(*a) - n)
                .abs()
                .total_cmp(&(count(*b) - n).abs())
                .then(b.total_cmp(a))
        })
        .unwrap_or(mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Tick label: short, trailing zeros trimmed, scientific for very small or large values.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A grid of panels with an overall title.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title over the whole figure (empty: none).
    pub title: String,
    /// Panels, laid out row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Width of one panel in pixels.
    pub panel_width: f64,
    /// Height of one panel in pixels.
    pub panel_height: f64,
}

impl Figure {
    /// An empty figure with `columns` panels per row (420 × 300 px each).
    pub fn new(title: &str, columns: usize) -> Self {
        Self {
            title: title.into(),
            panels: Vec::new(),
            columns: columns.max(1),
            panel_width: 420.0,
            panel_height: 300.0,
        }
    }

    /// The SVG document.
    pub fn to_svg(&self) -> String {
        let cols = self.columns.min(self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        let top = if self.title.is_empty() { 0.0 } else { 30.0 };
        let (w, h) = (
            cols as f64 * self.panel_width,
            top + rows as f64 * self.panel_height,
        );
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        if !self.title.is_empty() {
            let _ = writeln!(
                s,
                r#"<text x="{}" y="20" text-anchor="middle" font-size="15">{}</text>"#,
                w / 2.0,
                escape(&self.title)
            );
        }
        for (i, p) in self.panels.iter().enumerate() {
            let ox = (i % cols) as f64 * self.panel_width;
            let oy = top + (i / cols) as f64 * self.panel_height;
            self.panel_svg(&mut s, p, ox, oy);
        }
        s.push_str("</svg>\n");
        s
    }

    fn panel_svg(&self, s: &mut String, p: &Panel, ox: f64, oy: f64) {
        let (ml, mr, mt, mb) = (62.0, 12.0, 24.0, 40.0);
        let (xr, yr) = p.ranges();
        let area = Area {
            x0: ox + ml,
            y0: oy + mt,
            pw: self.panel_width - ml - mr,
            ph: self.panel_height - mt - mb,
            xr,
            yr,
        };
        area.axes(s, p, ox, oy);
        let clip = format!("c{}_{}", ox as i64, oy as i64);
        let _ = writeln!(
            s,
            r#"<clipPath id="{clip}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>"#,
            area.x0, area.y0, area.pw, area.ph
        );
        let _ = writeln!(s, r#"<g clip-path="url(#{clip})">"#);
        for se in &p.series {
            area.series(s, se);
        }
        s.push_str("</g>\n");
        area.legend(s, p);
    }

    /// Writes the SVG file.
    pub fn save(&self, path: &Path) -> Result<(), Error> {
        std::fs::write(path, self.to_svg()).map_err(Error::io("writing", path))
    }
}

/// A panel's plot area on the page, and the data ranges it shows.
struct Area {
    x0: f64,
    y0: f64,
    pw: f64,
    ph: f64,
    xr: (f64, f64),
    yr: (f64, f64),
}

impl Area {
    fn sx(&self, x: f64) -> f64 {
        self.x0 + (x - self.xr.0) / (self.xr.1 - self.xr.0) * self.pw
    }

    fn sy(&self, y: f64) -> f64 {
        self.y0 + self.ph - (y - self.yr.0) / (self.yr.1 - self.yr.0) * self.ph
    }

    /// The panel's title, frame, grid, tick labels and axis labels.
    fn axes(&self, s: &mut String, p: &Panel, ox: f64, oy: f64) {
        let (x0, y0, pw, ph) = (self.x0, self.y0, self.pw, self.ph);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle" font-size="12">{}</text>"#,
            x0 + pw / 2.0,
            oy + 16.0,
            escape(&p.title)
        );
        let _ = writeln!(
            s,
            r##"<rect x="{x0}" y="{y0}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>"##
        );
        for t in nice_ticks(self.xr.0, self.xr.1, 6) {
            let x = self.sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x}" y1="{y0}" x2="{x}" y2="{}" stroke="#eee"/>"##,
                y0 + ph
            );
            let _ = writeln!(
                s,
                r#"<text x="{x}" y="{}" text-anchor="middle">{}</text>"#,
                y0 + ph + 14.0,
                tick_label(t)
            );
        }
        for t in nice_ticks(self.yr.0, self.yr.1, 5) {
            let y = self.sy(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x0}" y1="{y}" x2="{}" y2="{y}" stroke="#eee"/>"##,
                x0 + pw
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{}" text-anchor="end">{}</text>"#,
                x0 - 4.0,
                y + 4.0,
                tick_label(t)
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            x0 + pw / 2.0,
            y0 + ph + 32.0,
            escape(&p.x_label)
        );
        let (lx, ly) = (ox + 14.0, y0 + ph / 2.0);
        let _ = writeln!(
            s,
            r#"<text x="{lx}" y="{ly}" text-anchor="middle" transform="rotate(-90 {lx} {ly})">{}</text>"#,
            escape(&p.y_label)
        );
    }

    /// One series: a dot per finite point, or a polyline per run of finite points.
    fn series(&self, s: &mut String, se: &Series) {
        let col = PALETTE[se.color % PALETTE.len()];
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        if se.style == Style::Scatter {
            for &(x, y) in se.points.iter().filter(|p| finite(p)) {
                let _ = writeln!(
                    s,
                    r#"<circle cx="{:.2}" cy="{:.2}" r="{}" fill="{col}" fill-opacity="{}"/>"#,
                    self.sx(x),
                    self.sy(y),
                    se.width,
                    se.opacity
                );
            }
            return;
        }
        let dash = if se.style == Style::Dashed {
            r#" stroke-dasharray="6 4""#
        } else {
            ""
        };
        for run in se.points.split(|p| !finite(p)) {
            if run.len() < 2 {
                continue;
            }
            let pts: Vec<String> = run
                .iter()
                .map(|&(x, y)| format!("{:.2},{:.2}", self.sx(x), self.sy(y)))
                .collect();
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{col}" stroke-width="{}" stroke-opacity="{}"{dash}/>"#,
                pts.join(" "),
                se.width,
                se.opacity
            );
        }
    }

    /// The legend of the labelled series, top right inside the plot area.
    fn legend(&self, s: &mut String, p: &Panel) {
        let labelled = p.series.iter().filter(|s| !s.label.is_empty());
        for (k, se) in labelled.enumerate() {
            let col = PALETTE[se.color % PALETTE.len()];
            let (lx, ly) = (self.x0 + self.pw - 130.0, self.y0 + 12.0 + 13.0 * k as f64);
            match se.style {
                Style::Scatter => {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{}" cy="{}" r="3" fill="{col}"/>"#,
                        lx + 9.0,
                        ly - 4.0
                    );
                }
                _ => {
                    let dash = if se.style == Style::Dashed {
                        r#" stroke-dasharray="4 3""#
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        s,
                        r#"<line x1="{lx}" y1="{}" x2="{}" y2="{}" stroke="{col}" stroke-width="2"{dash}/>"#,
                        ly - 4.0,
                        lx + 18.0,
                        ly - 4.0
                    );
                }
            }
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{ly}">{}</text>"#,
                lx + 22.0,
                escape(&se.label)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover() {
        assert_eq!(
            nice_ticks(0.0, 1.0, 5),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        let t = nice_ticks(-0.037, 0.112, 6);
        assert!(t.len() >= 4 && t[0] >= -0.037 && *t.last().unwrap() <= 0.112);
        assert_eq!(tick_label(0.25), "0.25");
        assert_eq!(tick_label(2.0), "2");
        assert_eq!(tick_label(1e-6), "1.0e-6");
    }

    #[test]
    fn figure_has_every_series_and_escapes_text() {
        let mut f = Figure::new("a < b", 2);
        let mut p = Panel::new("x", "t (s)", "x (m)");
        p.line(
            "demo",
            vec![
                (0.0, 0.0),
                (1.0, 1.0),
                (f64::NAN, 0.0),
                (2.0, 1.0),
                (3.0, 0.0),
            ],
            0,
        );
        p.scatter("data", vec![(0.5, 0.5)], 1);
        p.dashed("", vec![(0.0, 1.0), (1.0, 0.0)], 2);
        f.panels.push(p.clone());
        f.panels.push(p);
        let svg = f.to_svg();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("a &lt; b"));
        assert_eq!(svg.matches("<polyline").count(), 6, "NaN splits the line");
        assert_eq!(svg.matches("stroke-dasharray=\"6 4\"").count(), 2);
    }
}
