//! Pieces shared by the GMM and FGMM fits: options, standardization of the (s, f*) data,
//! log-sum-exp and the k-means++ initialization.

use nalgebra::{Matrix2, Vector2};

use crate::error::MotionError;
use lfd_prng::SplitMix64;

/// A 2-D data point o_t = (s, f*) (section II-B).
pub type Point = [f64; 2];

/// Options of the EM fits (GMM and FGMM).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmOptions {
    /// Number of components n_g.
    pub components: usize,
    /// Seed of the k-means++ initializations.
    pub seed: u64,
    /// Independent initializations; the fit with the best log-likelihood is kept.
    pub restarts: usize,
    /// Iteration limit per run.
    pub max_iter: usize,
    /// Stop when the log-likelihood gains less than `tol · n_points` per iteration.
    pub tol: f64,
    /// Smallest covariance eigenvalue (in standardized units, where each coordinate has unit variance).
    pub var_floor: f64,
}

impl Default for EmOptions {
    fn default() -> Self {
        Self {
            components: 2,
            seed: 1,
            restarts: 5,
            max_iter: 300,
            tol: 1e-9,
            var_floor: 1e-6,
        }
    }
}

impl EmOptions {
    /// Checks ranges, naming the field.
    pub fn validate(&self) -> Result<(), MotionError> {
        let bad = |field, value: f64, allowed| {
            Err(MotionError::InvalidParam {
                field,
                value,
                allowed,
            })
        };
        if !(1..=64).contains(&self.components) {
            return bad("components", self.components as f64, "an integer in 1..=64");
        }
        if !(1..=1000).contains(&self.restarts) {
            return bad("restarts", self.restarts as f64, "an integer in 1..=1000");
        }
        if self.max_iter == 0 {
            return bad("max_iter", 0.0, ">= 1");
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return bad("tol", self.tol, "finite and >= 0");
        }
        if !(self.var_floor.is_finite() && self.var_floor > 0.0) {
            return bad("var_floor", self.var_floor, "finite and > 0");
        }
        Ok(())
    }
}

/// Affine per-coordinate standardization z = (o − mean)/scale, so that one variance floor and
/// PCA make sense although s ∈ [0, 1] and f* is in metres. Fits are made in z; densities in the
/// data space differ by the constant Jacobian `log_jacobian` per point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Standardizer {
    /// Mean of each coordinate.
    pub mean: [f64; 2],
    /// Standard deviation of each coordinate (1 where the coordinate is constant).
    pub scale: [f64; 2],
}

impl Standardizer {
    /// From the data.
    pub fn fit(points: &[Point]) -> Self {
        let n = points.len().max(1) as f64;
        let mut mean = [0.0; 2];
        for p in points {
            mean[0] += p[0] / n;
            mean[1] += p[1] / n;
        }
        let mut var = [0.0; 2];
        for p in points {
            var[0] += (p[0] - mean[0]).powi(2) / n;
            var[1] += (p[1] - mean[1]).powi(2) / n;
        }
        let sc = |v: f64, m: f64| {
            let s = v.sqrt();
            if s > 1e-12 * m.abs().max(1e-300) && s > 1e-300 {
                s
            } else {
                1.0
            }
        };
        Self {
            mean,
            scale: [sc(var[0], mean[0]), sc(var[1], mean[1])],
        }
    }

    /// One common scale for both coordinates (the root of the larger variance), so rotations,
    /// PCA and the curved axes of the FGMM keep the data's geometry (the principal axis of a wide,
    /// flat cloud stays along s instead of being turned towards 45° by per-axis scaling).
    pub fn fit_isotropic(points: &[Point]) -> Self {
        let st = Self::fit(points);
        let s = st.scale[0].max(st.scale[1]);
        Self {
            mean: st.mean,
            scale: [s, s],
        }
    }

    /// Data point → standardized.
    pub fn forward(&self, p: &Point) -> Vector2<f64> {
        Vector2::new(
            (p[0] - self.mean[0]) / self.scale[0],
            (p[1] - self.mean[1]) / self.scale[1],
        )
    }

    /// Log-density correction: log p_data = log p_z + `log_jacobian()`.
    pub fn log_jacobian(&self) -> f64 {
        -(self.scale[0] * self.scale[1]).ln()
    }
}

/// log Σ exp(x_i), stable.
pub fn log_sum_exp(xs: &[f64]) -> f64 {
    let m = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + xs.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Replaces the log-weights `lp` by their normalized exponentials (posteriors, the softmax) and
/// returns log Σ exp(lp) as (largest term, Σ exp(lp − largest) ≥ 1), for a [`LogSum`]. The
/// largest term's exponential is 1 and not computed, and one division serves all terms. With
/// no finite largest term the weights become uniform.
pub fn softmax_in_place(lp: &mut [f64]) -> (f64, f64) {
    let (mut top, mut mx) = (0, f64::NEG_INFINITY);
    for (i, &l) in lp.iter().enumerate() {
        if l > mx {
            (top, mx) = (i, l);
        }
    }
    if !mx.is_finite() {
        let uniform = 1.0 / lp.len() as f64;
        lp.iter_mut().for_each(|l| *l = uniform);
        return (mx, 1.0);
    }
    let mut sum = 0.0;
    for (i, l) in lp.iter_mut().enumerate() {
        // Below e^-700 a term is lost in the sum anyway; `exp` takes a slow path there.
        let d = *l - mx;
        *l = if i == top {
            1.0
        } else if d < -700.0 {
            0.0
        } else {
            d.exp()
        };
        sum += *l;
    }
    let inv = 1.0 / sum;
    lp.iter_mut().for_each(|l| *l *= inv);
    (mx, sum)
}

/// Σ_t (m_t + ln s_t) over many points, each s_t ≥ 1 (a softmax's normalizer, see
/// [`softmax_in_place`]): the s_t are multiplied and the product's logarithm is taken only when
/// it grows large — a few logarithms per E-step instead of one per point.
#[derive(Debug, Clone, Copy)]
pub struct LogSum {
    offset: f64,
    product: f64,
}

impl Default for LogSum {
    fn default() -> Self {
        Self {
            offset: 0.0,
            product: 1.0,
        }
    }
}

impl LogSum {
    /// Adds `log_scale + ln(factor)`.
    #[inline]
    pub fn add(&mut self, (log_scale, factor): (f64, f64)) {
        self.offset += log_scale;
        self.product *= factor;
        // Factors are below 2⁶⁴ in practice (at most the number of components): no overflow.
        if self.product > 1e200 {
            self.offset += self.product.ln();
            self.product = 1.0;
        }
    }

    /// The sum so far.
    pub fn total(&self) -> f64 {
        self.offset + self.product.ln()
    }
}

/// Number of distinct points (exact comparison), capped at `cap`.
pub fn distinct_points(points: &[Vector2<f64>], cap: usize) -> usize {
    let mut seen: Vec<Vector2<f64>> = Vec::new();
    for p in points {
        if !seen.contains(p) {
            seen.push(*p);
            if seen.len() >= cap {
                break;
            }
        }
    }
    seen.len()
}

/// Checks the data can support `k` components.
pub fn check_data(points: &[Point], k: usize) -> Result<(), MotionError> {
    if let Some(p) = points
        .iter()
        .find(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(MotionError::Degenerate(format!(
            "non-finite data point ({}, {})",
            p[0], p[1]
        )));
    }
    let z: Vec<Vector2<f64>> = points.iter().map(|p| Vector2::new(p[0], p[1])).collect();
    let d = distinct_points(&z, k);
    if d < k {
        return Err(MotionError::Degenerate(format!(
            "{k} components requested but the data has only {d} distinct point(s)"
        )));
    }
    Ok(())
}

/// k-means++ seeding (Arthur & Vassilvitskii 2007) followed by a few Lloyd iterations; returns
/// the hard assignment of every point to one of `k` clusters (each non-empty).
pub fn kmeans_pp(z: &[Vector2<f64>], k: usize, rng: &mut SplitMix64) -> Vec<usize> {
    let n = z.len();
    let mut centres: Vec<Vector2<f64>> = Vec::with_capacity(k);
    centres.push(z[(rng.next_u64() % n as u64) as usize]);
    let mut d2: Vec<f64> = z.iter().map(|p| (p - centres[0]).norm_squared()).collect();
    while centres.len() < k {
        let i = rng.weighted_index(&d2).unwrap_or(0);
        centres.push(z[i]);
        for (d, p) in d2.iter_mut().zip(z) {
            *d = d.min((p - z[i]).norm_squared());
        }
    }
    let mut assign = vec![0usize; n];
    let mut sum = vec![Vector2::zeros(); k];
    let mut cnt = vec![0usize; k];
    for _ in 0..20 {
        let mut changed = false;
        for (a, p) in assign.iter_mut().zip(z) {
            let mut best = 0;
            let mut best_d2 = f64::INFINITY;
            for (i, c) in centres.iter().enumerate() {
                let d2 = (p - c).norm_squared();
                if d2 < best_d2 {
                    (best, best_d2) = (i, d2);
                }
            }
            changed |= *a != best;
            *a = best;
        }
        sum.iter_mut().for_each(|v| *v = Vector2::zeros());
        cnt.iter_mut().for_each(|c| *c = 0);
        for (a, p) in assign.iter().zip(z) {
            sum[*a] += p;
            cnt[*a] += 1;
        }
        for c in 0..k {
            if cnt[c] > 0 {
                centres[c] = sum[c] / cnt[c] as f64;
            }
        }
        if !changed {
            break;
        }
    }
    // An empty cluster takes the point farthest from its centre (there are >= k distinct points).
    for c in 0..k {
        if !assign.contains(&c) {
            let far = (0..n)
                .filter(|&i| assign.iter().filter(|&&a| a == assign[i]).count() > 1)
                .max_by(|&i, &j| {
                    (z[i] - centres[assign[i]])
                        .norm_squared()
                        .total_cmp(&(z[j] - centres[assign[j]]).norm_squared())
                });
            if let Some(i) = far {
                assign[i] = c;
            }
        }
    }
    assign
}

/// Weighted mean, covariance (normalized by Σw) and Σw of points: two passes, the second about
/// the mean (no cancellation).
pub fn weighted_moments(z: &[Vector2<f64>], w: &[f64]) -> (Vector2<f64>, Matrix2<f64>, f64) {
    weighted_moments_strided(z, w, 1, 0)
}

/// [`weighted_moments`] with point t's weight at `w[t·stride + offset]` (one component's column
/// of a points × components table), read in place.
pub fn weighted_moments_strided(
    z: &[Vector2<f64>],
    w: &[f64],
    stride: usize,
    offset: usize,
) -> (Vector2<f64>, Matrix2<f64>, f64) {
    let weights = || w[offset..].iter().step_by(stride);
    let (mut sw, mut mean) = (0.0, Vector2::zeros());
    for (p, wi) in z.iter().zip(weights()) {
        sw += wi;
        mean += p * *wi;
    }
    mean /= sw;
    let mut cov = Matrix2::zeros();
    for (p, wi) in z.iter().zip(weights()) {
        let d = p - mean;
        cov += d * d.transpose() * *wi;
    }
    (mean, cov / sw, sw)
}

/// Symmetric 2×2 eigen-decomposition: eigenvalues descending and the matching unit eigenvectors
/// (as rows of the returned rotation, first row the major axis; the sign is fixed so that the
/// major axis points towards +s, making fits deterministic).
pub fn eigen_sym2(c: &Matrix2<f64>) -> ([f64; 2], Matrix2<f64>) {
    let (a, b, d) = (c[(0, 0)], 0.5 * (c[(0, 1)] + c[(1, 0)]), c[(1, 1)]);
    let m = 0.5 * (a + d);
    let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    let (l1, l2) = (m + r, m - r);
    // Angle of the major axis.
    let theta = 0.5 * (2.0 * b).atan2(a - d);
    let (mut c1, mut s1) = (theta.cos(), theta.sin());
    if c1 < 0.0 || (c1 == 0.0 && s1 < 0.0) {
        c1 = -c1;
        s1 = -s1;
    }
    let q = Matrix2::new(c1, s1, -s1, c1);
    ([l1, l2], q)
}

/// Clamps the eigenvalues of a symmetric 2×2 matrix to at least `floor` — the maximizer of the
/// Gaussian likelihood under that constraint, so EM with the floor stays monotone.
pub fn floor_cov(c: &Matrix2<f64>, floor: f64) -> Matrix2<f64> {
    let ([l1, l2], q) = eigen_sym2(c);
    let l = Matrix2::new(l1.max(floor), 0.0, 0.0, l2.max(floor));
    q.transpose() * l * q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_decomposition_reconstructs() {
        let c = Matrix2::new(2.0, 0.7, 0.7, 0.5);
        let ([l1, l2], q) = eigen_sym2(&c);
        assert!(l1 >= l2);
        let back = q.transpose() * Matrix2::new(l1, 0.0, 0.0, l2) * q;
        assert!((back - c).norm() < 1e-12);
        assert!((q * q.transpose() - Matrix2::identity()).norm() < 1e-12);
        let f = floor_cov(&Matrix2::new(1.0, 1.0, 1.0, 1.0), 0.1);
        assert!((eigen_sym2(&f).0[1] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn lse_is_stable() {
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(log_sum_exp(&[f64::NEG_INFINITY]), f64::NEG_INFINITY);
        let mut lp = [-1000.0, -1001.0, -1003.5];
        let expect = log_sum_exp(&lp);
        let posteriors: Vec<f64> = lp.iter().map(|l| (l - expect).exp()).collect();
        let (mx, sum) = softmax_in_place(&mut lp);
        assert!((mx + sum.ln() - expect).abs() < 1e-12);
        for (p, q) in lp.iter().zip(&posteriors) {
            assert!((p - q).abs() < 1e-12, "{p} vs {q}");
        }
        let mut none = [f64::NEG_INFINITY; 4];
        assert_eq!(softmax_in_place(&mut none).0, f64::NEG_INFINITY);
        assert_eq!(none, [0.25; 4]);
        // LogSum over many points equals the sum of per-point logarithms.
        let mut r = SplitMix64::new(4);
        let (mut direct, mut acc) = (0.0, LogSum::default());
        for _ in 0..5000 {
            let (m, s) = (r.uniform(-50.0, 5.0), r.uniform(1.0, 64.0));
            direct += m + s.ln();
            acc.add((m, s));
        }
        assert!(
            (acc.total() - direct).abs() < 1e-9 * direct.abs(),
            "{} vs {direct}",
            acc.total()
        );
    }

    #[test]
    fn kmeans_assigns_every_cluster() {
        let mut r = SplitMix64::new(1);
        let z: Vec<Vector2<f64>> = (0..50).map(|i| Vector2::new((i % 5) as f64, 0.0)).collect();
        let a = kmeans_pp(&z, 5, &mut r);
        for c in 0..5 {
            assert!(a.contains(&c));
        }
    }
}
