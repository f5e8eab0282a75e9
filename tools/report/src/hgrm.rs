//! The daemon's `.hgrm` latency files: read, summarised for the page, plotted.

use std::path::Path;

use crate::error::Error;
use crate::svg::{Figure, Panel};

/// The histograms the plot shows, in panel order.
const PLOTTED: [&str; 4] = ["wake_error_ns", "compute_ns", "plant_rtt_ns", "period_ns"];

/// The (value in ms, percentile as a fraction, count) rows of the `.hgrm` file at `path`.
pub(crate) fn read(path: &Path) -> Result<Vec<(f64, f64, u64)>, Error> {
    let text = std::fs::read_to_string(path).map_err(Error::io("reading", path))?;
    parse(path, &text)
}

fn parse(path: &Path, text: &str) -> Result<Vec<(f64, f64, u64)>, Error> {
    lfd_rt::latency::parse_hgrm(text).map_err(|reason| Error::Hgrm {
        path: path.to_path_buf(),
        reason,
    })
}

/// The value (ms) at the first row at or past each of `percentiles`, the largest value and
/// the count.
pub(crate) fn percentiles(path: &Path, percentiles: &[f64]) -> Result<(Vec<f64>, f64, u64), Error> {
    let rows = read(path)?;
    let Some(last) = rows.last() else {
        return Err(Error::Hgrm {
            path: path.to_path_buf(),
            reason: "no percentile rows".to_owned(),
        });
    };
    let at = |p: f64| {
        rows.iter()
            .find(|(_, q, _)| *q >= p)
            .map_or(last.0, |r| r.0)
    };
    Ok((percentiles.iter().map(|p| at(*p)).collect(), last.0, last.2))
}

/// Plots each histogram's percentile distribution (latency against 1/(1 − percentile), the
/// HdrHistogram plotter's layout) from the `.hgrm` files in `dir` into `out`.
pub fn plot_hgrm_dir(dir: &Path, out: &Path, title: &str) -> Result<(), Error> {
    let mut fig = Figure::new(title, 2);
    for (i, name) in PLOTTED.iter().enumerate() {
        let path = dir.join(format!("{name}.hgrm"));
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = parse(&path, &text)?
            .iter()
            .filter(|(_, p, _)| *p < 1.0)
            .map(|(v_ms, p, _)| ((1.0 / (1.0 - p)).log10(), v_ms * 1000.0))
            .collect();
        let mut panel = Panel::new(
            name,
            "percentile: log10(1/(1-p))  (2 = p99, 3 = p99.9)",
            "µs",
        );
        panel.line(name, pts, i);
        fig.panels.push(panel);
    }
    if fig.panels.is_empty() {
        return Err(Error::NoHgrm {
            dir: dir.to_path_buf(),
        });
    }
    fig.save(out)
}
