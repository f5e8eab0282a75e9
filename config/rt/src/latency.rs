//! Fixed-bound latency histograms, their summaries and the `.hgrm` text format.
//!
//! Histograms are created once with `new_with_bounds` and never auto-resize, so recording on
//! a real-time thread never allocates. Values are nanoseconds; anything above the upper
//! bound is clamped to it (and so still counted, as a maximum).

use std::fmt::Write as _;

use hdrhistogram::Histogram;

/// Largest value a histogram holds: 1 s, a thousand periods (larger values are clamped).
pub const HIGHEST_NS: u64 = 1_000_000_000;

/// Significant decimal digits kept (1 % resolution): keeps a histogram small enough
/// (~2.3 k counters) that the loop's snapshot copy costs microseconds, not a tick.
pub const SIGFIGS: u8 = 2;

/// A nanosecond histogram that never resizes.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    hist: Histogram<u64>,
}

/// Percentiles of one histogram, in nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LatencySummary {
    /// Values recorded.
    pub count: u64,
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// 99.99th percentile.
    pub p9999: u64,
    /// Largest value.
    pub max: u64,
    /// Arithmetic mean.
    pub mean: f64,
}

impl LatencySummary {
    /// JSON with the keys of lfdd's `stats.json` (values in ns): count, p50, p90, p99, p999,
    /// p9999, max, mean — the one shape every lfd report of a histogram uses.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "count": self.count, "p50": self.p50, "p90": self.p90, "p99": self.p99,
            "p999": self.p999, "p9999": self.p9999, "max": self.max, "mean": self.mean,
        })
    }
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    /// A histogram for 1 ns … [`HIGHEST_NS`] at [`SIGFIGS`] digits (allocates once, here).
    pub fn new() -> Self {
        let hist =
            Histogram::new_with_bounds(1, HIGHEST_NS, SIGFIGS).expect("constant bounds are valid");
        LatencyHistogram { hist }
    }

    /// Records one value; out-of-range values are clamped to the bounds. Never allocates.
    #[inline]
    pub fn record(&mut self, value_ns: u64) {
        // Clamped, so `record` cannot fail and cannot resize.
        let _ = self.hist.record(value_ns.clamp(1, HIGHEST_NS));
    }

    /// Adds every count of `other` (same bounds, so no allocation).
    pub fn add(&mut self, other: &LatencyHistogram) {
        let _ = self.hist.add(&other.hist);
    }

    /// Copies `other` into `self` without allocating.
    pub fn copy_from(&mut self, other: &LatencyHistogram) {
        self.hist.reset();
        self.add(other);
    }

    /// Forgets every value.
    pub fn reset(&mut self) {
        self.hist.reset();
    }

    /// Values recorded.
    pub fn count(&self) -> u64 {
        self.hist.len()
    }

    /// The underlying histogram, for tools.
    pub fn inner(&self) -> &Histogram<u64> {
        &self.hist
    }

    /// Percentiles (zero when empty).
    pub fn summary(&self) -> LatencySummary {
        if self.hist.is_empty() {
            return LatencySummary::default();
        }
        let q = |q: f64| self.hist.value_at_quantile(q);
        LatencySummary {
            count: self.hist.len(),
            p50: q(0.50),
            p90: q(0.90),
            p99: q(0.99),
            p999: q(0.999),
            p9999: q(0.9999),
            max: self.hist.max(),
            mean: self.hist.mean(),
        }
    }

    /// The HdrHistogram percentile distribution (the Java `outputPercentileDistribution`
    /// four-column layout that its plotter reads), values in milliseconds.
    pub fn to_hgrm(&self) -> String {
        const SCALE: f64 = 1e6; // ns → ms
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:>12} {:>14} {:>10} {:>14}\n",
            "Value", "Percentile", "TotalCount", "1/(1-Percentile)"
        );
        let mut total = 0u64;
        if !self.hist.is_empty() {
            for v in self.hist.iter_quantiles(5) {
                total += v.count_since_last_iteration();
                let pct = v.quantile_iterated_to();
                let value = v.value_iterated_to() as f64 / SCALE;
                if pct < 1.0 {
                    let _ = writeln!(
                        out,
                        "{value:12.6} {pct:2.12} {total:10} {:14.2}",
                        1.0 / (1.0 - pct)
                    );
                } else {
                    let _ = writeln!(out, "{value:12.6} {pct:2.12} {total:10}");
                }
            }
        }
        let (mean, stdev, max) = if self.hist.is_empty() {
            (0.0, 0.0, 0.0)
        } else {
            (
                self.hist.mean() / SCALE,
                self.hist.stdev() / SCALE,
                self.hist.max() as f64 / SCALE,
            )
        };
        let _ = writeln!(
            out,
            "#[Mean    = {mean:12.6}, StdDeviation   = {stdev:12.6}]"
        );
        let _ = writeln!(
            out,
            "#[Max     = {max:12.6}, Total count    = {:12}]",
            self.hist.len()
        );
        let _ = writeln!(
            out,
            "#[Buckets = {:12}, SubBuckets     = {:12}]",
            self.hist.buckets(),
            self.hist.distinct_values()
        );
        out
    }
}

/// Parses the value and percentile columns of a `.hgrm` file (for tests and tools).
pub fn parse_hgrm(text: &str) -> Result<Vec<(f64, f64, u64)>, String> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("Value") {
            continue;
        }
        let cols: Vec<&str> = line.split_whitespace().collect();
        if cols.len() < 3 {
            return Err(format!("line {}: expected at least 3 columns", i + 1));
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| format!("line {}: {s:?} is not a number", i + 1))
        };
        let count = cols[2]
            .parse::<u64>()
            .map_err(|_| format!("line {}: {:?} is not a count", i + 1, cols[2]))?;
        rows.push((num(cols[0])?, num(cols[1])?, count));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_uniform_ramp() {
        let mut h = LatencyHistogram::new();
        for v in 1..=10_000u64 {
            h.record(v * 1000);
        }
        let s = h.summary();
        assert_eq!(s.count, 10_000);
        let near = |a: u64, b: u64| (a as f64 - b as f64).abs() <= b as f64 * 0.01;
        assert!(near(s.p50, 5_000_000), "{}", s.p50);
        assert!(near(s.p99, 9_900_000), "{}", s.p99);
        assert!(near(s.max, 10_000_000), "{}", s.max);
    }

    #[test]
    fn out_of_range_is_clamped_and_counted() {
        let mut h = LatencyHistogram::new();
        h.record(0);
        h.record(u64::MAX);
        assert_eq!(h.count(), 2);
        assert!(h.summary().max >= HIGHEST_NS);
    }

    #[test]
    fn hgrm_round_trips_counts_and_is_monotonic() {
        let mut h = LatencyHistogram::new();
        for v in [1_000u64, 2_000, 2_000, 50_000, 1_000_000] {
            h.record(v);
        }
        let text = h.to_hgrm();
        assert!(text.starts_with("       Value     Percentile TotalCount 1/(1-Percentile)"));
        let rows = parse_hgrm(&text).unwrap();
        assert!(!rows.is_empty());
        assert_eq!(rows.last().unwrap().2, 5);
        assert_eq!(rows.last().unwrap().1, 1.0);
        for w in rows.windows(2) {
            assert!(w[1].0 >= w[0].0 && w[1].1 >= w[0].1 && w[1].2 >= w[0].2);
        }
        assert!(text.contains("#[Max     ="));
    }

    #[test]
    fn copy_from_equals_source() {
        let mut a = LatencyHistogram::new();
        for v in 1..100u64 {
            a.record(v * 37);
        }
        let mut b = LatencyHistogram::new();
        b.record(5);
        b.copy_from(&a);
        assert_eq!(a.summary(), b.summary());
    }
}
