//! Fuzzy Gaussian mixture model of generalized single Gaussians (section II-C, eq. 13–17) and
//! its regression (section II-D, eq. 18–21).
//!
//! A component is a Gaussian whose principal axis is bent into a parabola: PCA of its weighted
//! points gives T and Q (eq. 13), a weighted least-squares parabola r2 = a r1² + b (eq. 14) in the
//! principal plane is the curved axis, and a point's density (eq. 17) multiplies a 1-D Gaussian in
//! the arc length l_a from the vertex to the point's foot on the parabola with one in the distance
//! l_b from the foot, summed over all feet. Fitting uses EM with fuzzy memberships, started from
//! the best GMM (straight components: eq. 17 is then eq. 8); of that GMM and the fuzzy-EM
//! result the fit keeps the one with the higher conditional likelihood Σ log p(f | s), so
//! FGMM(k) never ends below GMM(k) ([`FgmmSelection`]; the paper's joint likelihood is
//! selectable).

use nalgebra::{Matrix2, Vector2};

use crate::error::MotionError;
use crate::gmm::Gmm;
use crate::mixture::{
    EmOptions, LogSum, Point, Standardizer, check_data, eigen_sym2, kmeans_pp, log_sum_exp,
    softmax_in_place, weighted_moments,
};
use lfd_prng::SplitMix64;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A component's part is not integrated when its bound is this many e-folds below the largest
/// part (its share of the sum is then below 4e-18).
const SKIP_MARGIN: f64 = 40.0;

/// Reach of [`Sgm::part_bound`] along the arc, in σ̄_1^½: feet beyond it weigh below e^-50.
const BOUND_REACH: f64 = 10.0;

/// The trapezoid grid of [`Fgmm::regress_conditional_mean`], lengths in slice widths (the
/// component's extent along the vertical line).
#[derive(Debug, Clone, Copy)]
struct Quadrature {
    /// Grid spacing.
    spacing: f64,
    /// Half-width of the window around each centre.
    half_width: f64,
    /// Bound on one merged window's intervals, against a degenerate width (a single window
    /// holds 2 half_width / spacing ≈ 27; a broad window merged with a narrow crossing's a few
    /// hundred).
    max_intervals: usize,
}

const QUADRATURE: Quadrature = Quadrature {
    spacing: 0.6,
    half_width: 8.0,
    max_intervals: 2048,
};

/// Trapezoid sums of the density Σ_j exp(exponents_j(y)) over the union of `windows` (low, high,
/// width; at most 3). Overlapping windows
/// are merged into one uniform grid of `quad.spacing` times the narrowest width they hold: the
/// trapezoid rule is spectrally accurate for a smooth, decaying integrand only on a uniform grid
/// (a change of spacing inside a window costs its Euler–Maclaurin cancellation: measured 1e-4
/// relative errors instead of 1e-8).
fn integrate_windows(
    windows: &mut [(f64, f64, f64)],
    quad: &Quadrature,
    mut exponents: impl FnMut(f64, &mut [f64; 3]) -> usize,
) -> LogTrapezoid {
    let mut terms = [0.0; 3];
    windows.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut merged = [(0.0_f64, 0.0_f64, 0.0_f64); 3];
    let mut nm = 0;
    for w in windows.iter().take(3) {
        if nm > 0 && w.0 <= merged[nm - 1].1 {
            let last = &mut merged[nm - 1];
            last.1 = last.1.max(w.1);
            last.2 = last.2.min(w.2);
        } else {
            merged[nm] = *w;
            nm += 1;
        }
    }
    let mut sum = LogTrapezoid::new();
    for &(lo, hi, width) in &merged[..nm] {
        let intervals = ((hi - lo) / (quad.spacing * width)).ceil() as usize;
        let n = intervals.clamp(1, quad.max_intervals);
        sum.start_window();
        for k in 0..=n {
            let y = lo + (hi - lo) * k as f64 / n as f64;
            let n = exponents(y, &mut terms);
            sum.push(y, &terms[..n]);
        }
    }
    sum
}

/// Trapezoid sums ∫ p dy and ∫ y p dy of densities given as logarithms, accumulated in one pass:
/// the sums are kept relative to a log-density seen so far (`log_scale`, within e³⁰ of the
/// largest), so nothing under- or overflows and no buffer is needed.
struct LogTrapezoid {
    log_scale: f64,
    mass: f64,
    first: f64,
    /// Previous node (y, p relative to `log_scale`); None at a window's start.
    prev: Option<(f64, f64)>,
}

impl LogTrapezoid {
    fn new() -> Self {
        Self {
            log_scale: f64::NEG_INFINITY,
            mass: 0.0,
            first: 0.0,
            prev: None,
        }
    }

    /// The next node starts a new window (no interval joins it to the previous node).
    fn start_window(&mut self) {
        self.prev = None;
    }

    /// Adds the node at `y` whose density is Σ_j exp(`exponents[j]`).
    #[inline]
    fn push(&mut self, y: f64, exponents: &[f64]) {
        let top = exponents.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // Rescaling costs an exponential, so it waits until the densities have grown by e^30
        // (still far from overflow); on the rising side of a peak that is once or twice.
        if top > self.log_scale + 30.0 {
            let rescale = (self.log_scale - top).exp();
            self.mass *= rescale;
            self.first *= rescale;
            if let Some((_, p)) = self.prev.as_mut() {
                *p *= rescale;
            }
            self.log_scale = top;
        }
        let p: f64 = if top == f64::NEG_INFINITY {
            0.0
        } else {
            exponents.iter().map(|e| (e - self.log_scale).exp()).sum()
        };
        if let Some((y0, p0)) = self.prev {
            let dy = y - y0;
            self.mass += 0.5 * dy * (p0 + p);
            self.first += 0.5 * dy * (p0 * y0 + p * y);
        }
        self.prev = Some((y, p));
    }
}

/// Below this |a| (standardized units) the component is a straight Gaussian (a = 0): the
/// parabola is flat on the data's scale and the cubic for the feet becomes ill-conditioned.
pub const FLAT_CURVATURE: f64 = 1e-6;

/// One generalized single Gaussian θ_i = (Q_i, T_i, a_pi, b_pi, σ̄_1i, σ̄_2i) with weight α_i,
/// expressed in the standardized coordinates of its [`Fgmm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sgm {
    /// Mixing weight α_i.
    pub weight: f64,
    /// Translation T (weighted mean), eq. 13.
    pub t: Vector2<f64>,
    /// Rotation Q (rows: principal directions, first the major one): r = Q (o − T), eq. 13.
    pub q: Matrix2<f64>,
    /// Curvature a_p of the axis r2 = a r1² + b (eq. 14).
    pub a: f64,
    /// Offset b_p of the axis (eq. 14).
    pub b: f64,
    /// Variance σ̄_1 along the curved axis (arc length, eq. 15).
    pub var_arc: f64,
    /// Variance σ̄_2 across the axis (eq. 16).
    pub var_normal: f64,
}

/// Real roots z of 2a²z³ + (1 − 2a r2 + 2ab) z − r1 = 0: the r1-coordinates of the feet of the
/// normals from (r1, r2) to the parabola r2 = a r1² + b. Returns the count (1 to 3).
pub fn feet(a: f64, b: f64, r1: f64, r2: f64, out: &mut [f64; 3]) -> usize {
    Parabola::new(a, b).feet(r1, r2, out)
}

/// Arc length of r2 = a r1² + b from the vertex (r1 = 0) to r1 = z, signed like z (closed form
/// of ∫₀^z √(1 + 4a²x²) dx).
pub fn arc_length(a: f64, z: f64) -> f64 {
    Parabola::new(a, 0.0).arc_length(z)
}

/// A component's curved axis r2 = a r1² + b (eq. 14) with the constants its feet and arc lengths
/// need, computed once per component instead of once per point (the divisions were a large part
/// of eq. 17's cost).
#[derive(Debug, Clone, Copy)]
struct Parabola {
    a: f64,
    b: f64,
    /// 1 / (2a²), the cubic's leading coefficient inverted.
    inv_c3: f64,
    /// 1 / (4a), of the closed-form arc length.
    inv_4a: f64,
    flat: bool,
}

/// cos and sin of 2π/3, which step between the three trigonometric roots.
const COS_TWO_THIRDS_PI: f64 = -0.5;
const SIN_TWO_THIRDS_PI: f64 = 0.866_025_403_784_438_6;

impl Parabola {
    fn new(a: f64, b: f64) -> Self {
        Self {
            a,
            b,
            inv_c3: 0.5 / (a * a),
            inv_4a: 0.25 / a,
            flat: a.abs() < FLAT_CURVATURE,
        }
    }

    /// See [`feet`].
    #[inline]
    fn feet(&self, r1: f64, r2: f64, out: &mut [f64; 3]) -> usize {
        if self.flat {
            out[0] = r1;
            return 1;
        }
        let p = 1.0 - 2.0 * self.a * r2 + 2.0 * self.a * self.b;
        // Depressed cubic z³ + P z + R = 0.
        let (pp, rr) = (p * self.inv_c3, -r1 * self.inv_c3);
        let disc = 0.25 * rr * rr + pp * pp * pp * (1.0 / 27.0);
        let n = if disc > 0.0 {
            // One real root; Cardano in the form without cancellation.
            let h = -0.5 * rr;
            let w = h + h.signum() * disc.sqrt();
            let u = cbrt_for_polishing(w);
            out[0] = if u == 0.0 { 0.0 } else { u - pp / (3.0 * u) };
            1
        } else {
            // Three real roots (trigonometric form); P ≤ 0 here. cos(φ − 2πk/3) by rotating
            // (cos φ, sin φ): one sin_cos instead of three cos.
            let m = 2.0 * (-pp * (1.0 / 3.0)).sqrt();
            if m == 0.0 {
                out[0] = 0.0;
                1
            } else {
                let arg = (3.0 * rr / (pp * m)).clamp(-1.0, 1.0);
                let (sn, cs) = (arg.acos() * (1.0 / 3.0)).sin_cos();
                out[0] = m * cs;
                out[1] = m * (cs * COS_TWO_THIRDS_PI + sn * SIN_TWO_THIRDS_PI);
                out[2] = m * (cs * COS_TWO_THIRDS_PI - sn * SIN_TWO_THIRDS_PI);
                3
            }
        };
        // One Newton step polishes each root against the original cubic.
        let c3 = 2.0 * self.a * self.a;
        for z in out.iter_mut().take(n) {
            let g = c3 * *z * *z * *z + p * *z - r1;
            let dg = 3.0 * c3 * *z * *z + p;
            if dg.abs() > 1e-300 {
                *z -= g / dg;
            }
        }
        n
    }

    /// See [`arc_length`].
    #[inline]
    fn arc_length(&self, z: f64) -> f64 {
        if self.flat {
            return z;
        }
        let u = 2.0 * self.a * z;
        let root = (1.0 + u * u).sqrt();
        0.5 * z * root + asinh_with_root(u, root) * self.inv_4a
    }

    /// (l_a, l_b²) for foot z and principal-plane point r.
    #[inline]
    fn arc_and_normal2(&self, z: f64, r: Vector2<f64>) -> (f64, f64) {
        let dz = z - r[0];
        let dr = self.a * z * z + self.b - r[1];
        (self.arc_length(z), dz * dz + dr * dr)
    }
}

/// Below this |u|, [`asinh_with_root`] sums its Taylor series.
const ASINH_SERIES_MAX: f64 = 0.125;

/// asinh(u) given √(1 + u²): sign(u)·ln(|u| + √(1 + u²)), the plain logarithm being exact to a
/// few ulps of the result once |u| ≥ 1/8 (its argument then exceeds 1.13, and its rounding error
/// of 1e-16 is under 1e-15 of asinh(u)); below, where the logarithm would cancel, the odd Taylor
/// series to u¹⁷ (remainder < 1e-18 relative). `f64::asinh` and `ln_1p` cost about twice this.
#[inline]
fn asinh_with_root(u: f64, root: f64) -> f64 {
    let au = u.abs();
    if au >= ASINH_SERIES_MAX {
        return (au + root).ln().copysign(u);
    }
    // Coefficients (−1)ⁿ (2n)! / (4ⁿ (n!)² (2n + 1)), n = 1 … 8.
    const C: [f64; 8] = [
        -1.0 / 6.0,
        3.0 / 40.0,
        -5.0 / 112.0,
        35.0 / 1152.0,
        -63.0 / 2816.0,
        231.0 / 13312.0,
        -143.0 / 10240.0,
        6435.0 / 557_056.0,
    ];
    let u2 = u * u;
    let mut acc = C[7];
    for c in C[..7].iter().rev() {
        acc = acc * u2 + c;
    }
    u + u * u2 * acc
}

/// Cube root to about 1e-14 relative: a bit-level first guess (≈ 3 %) and two Halley steps, each
/// cubing the error. The cubic's Newton polish in [`Parabola::feet`] follows, so the last ulps
/// of a correctly rounded `cbrt` (a slow software routine on baseline x86-64) would be wasted.
#[inline]
fn cbrt_for_polishing(x: f64) -> f64 {
    let ax = x.abs();
    if !(ax > 1e-290 && ax < 1e290) {
        // Zero, subnormal, huge or not finite: outside the bit trick's range.
        return x.cbrt();
    }
    // Dividing the biased exponent by 3 (with the bias re-added) roughly takes the cube root.
    let mut y = f64::from_bits(ax.to_bits() / 3 + 0x2A9F_7893_782D_A1CE);
    for _ in 0..2 {
        let y3 = y * y * y;
        y *= (y3 + 2.0 * ax) / (2.0 * y3 + ax);
    }
    y.copysign(x)
}

/// Eq. 17's point-dependent part for one component, its per-component constants computed once.
#[derive(Debug, Clone, Copy)]
struct Kernel {
    q: Matrix2<f64>,
    t: Vector2<f64>,
    axis: Parabola,
    /// 1/(2σ̄_1) and 1/(2σ̄_2).
    ia: f64,
    inn: f64,
}

impl Kernel {
    fn new(c: &Sgm) -> Self {
        Self {
            q: c.q,
            t: c.t,
            axis: Parabola::new(c.a, c.b),
            ia: 0.5 / c.var_arc,
            inn: 0.5 / c.var_normal,
        }
    }

    /// log Σ_j exp(−½ l_aj²/σ̄_1 − ½ l_bj²/σ̄_2) at the standardized point `o`.
    #[inline]
    fn log_kernel(&self, o: &Vector2<f64>) -> f64 {
        let mut terms = [0.0; 3];
        let n = self.exponents(o, &mut terms);
        if n == 1 {
            terms[0]
        } else {
            log_sum_exp(&terms[..n])
        }
    }

    /// The exponents −½ l_aj²/σ̄_1 − ½ l_bj²/σ̄_2 of the point's feet (all ≤ 0); their count.
    #[inline]
    fn exponents(&self, o: &Vector2<f64>, out: &mut [f64; 3]) -> usize {
        let r = self.q * (o - self.t);
        let mut z = [0.0; 3];
        let n = self.axis.feet(r[0], r[1], &mut z);
        for j in 0..n {
            let (la, lb2) = self.axis.arc_and_normal2(z[j], r);
            out[j] = -la * la * self.ia - lb2 * self.inn;
        }
        n
    }
}

impl Sgm {
    /// The straight unit Gaussian at the origin with weight 1 (a placeholder for a component
    /// that lost all its points).
    pub const UNIT: Sgm = Sgm {
        weight: 1.0,
        t: Vector2::new(0.0, 0.0),
        q: Matrix2::new(1.0, 0.0, 0.0, 1.0),
        a: 0.0,
        b: 0.0,
        var_arc: 1.0,
        var_normal: 1.0,
    };

    /// log(α_i p(o|θ_i)) by eq. 17 for a standardized point `o`.
    pub fn log_weighted_density(&self, o: &Vector2<f64>) -> f64 {
        Kernel::new(self).log_kernel(o) + self.log_norm()
    }

    /// log α_i − log 2π − ½ log(σ̄_1 σ̄_2): the constant part of log(α_i p) (eq. 17).
    fn log_norm(&self) -> f64 {
        self.weight.ln() - LN_2PI - 0.5 * (self.var_arc * self.var_normal).ln()
    }

    /// Points where the component's curved axis (eq. 19: ō = Qᵀ c + T, c = (z, a z² + b)) crosses
    /// the vertical line at standardized input `x`: (output y, arc length l_a) for each, at most 2.
    pub fn axis_at(&self, x: f64, out: &mut [(f64, f64); 2]) -> usize {
        let mut crossings = [(0.0, 0.0, 0.0); 2];
        let n = self.axis_crossings(x, &mut crossings);
        for (o, &(y, la, _)) in out.iter_mut().zip(&crossings[..n]) {
            *o = (y, la);
        }
        n
    }

    /// As [`Sgm::axis_at`], with each crossing's foot parameter z: (y, l_a, z).
    fn axis_crossings(&self, x: f64, out: &mut [(f64, f64, f64); 2]) -> usize {
        // Data coordinate k of Qᵀc + T is T_k + q1_k z + q2_k (a z² + b), q1/q2 the rows of Q.
        let (q1, q2) = (self.q.row(0), self.q.row(1));
        let qa = self.a * q2[0];
        let qb = q1[0];
        let qc = self.b * q2[0] + self.t[0] - x;
        let mut zs = [0.0; 2];
        let n = if qa.abs() < 1e-12 * qb.abs().max(1e-300) || qa == 0.0 {
            if qb.abs() < 1e-300 {
                0
            } else {
                zs[0] = -qc / qb;
                1
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                0
            } else {
                // Stable quadratic roots.
                let sq = disc.sqrt();
                let h = -0.5 * (qb + qb.signum() * sq);
                if h == 0.0 {
                    zs[0] = 0.0;
                    1
                } else {
                    zs[0] = h / qa;
                    zs[1] = qc / h;
                    2
                }
            }
        };
        for j in 0..n {
            let z = zs[j];
            let c2 = self.a * z * z + self.b;
            out[j] = (self.t[1] + q1[1] * z + q2[1] * c2, arc_length(self.a, z), z);
        }
        n
    }

    /// One component's (log scale, ∫ p df, ∫ f p df) along the vertical line at standardized
    /// input `x` (see [`Fgmm::regress_conditional_mean`]), the mass and first moment relative
    /// to e^(log scale).
    fn conditional_part(&self, x: f64, quad: &Quadrature) -> (f64, f64, f64) {
        let mut crossings = [(0.0, 0.0, 0.0); 2];
        let kernel = Kernel::new(self);
        // The straight (a = 0) version's conditional mean and slice width (its GMR, eq. 10–12).
        let sss = self.q[(0, 0)].powi(2) * self.var_arc + self.q[(1, 0)].powi(2) * self.var_normal;
        let sfs = self.q[(0, 0)] * self.q[(0, 1)] * self.var_arc
            + self.q[(1, 0)] * self.q[(1, 1)] * self.var_normal;
        let straight = self.t[1] + sfs / sss.max(1e-300) * (x - self.t[0]);
        let straight_width = self.slice_width_at(0.0);
        let m = self.axis_crossings(x, &mut crossings);
        // Windows of ± half_width local widths around the straight mean and each crossing of
        // the curved axis (crossings far out along the arc carry no mass and are skipped),
        // as (low, high, width); merged where they overlap, each on a uniform grid as fine as
        // the narrowest width it holds.
        let mut win = [(0.0, 0.0, 0.0); 3];
        let mut nw = 0;
        let half = |width: f64| quad.half_width * width;
        for &(y, la, z) in &crossings[..m] {
            if la.abs() < quad.half_width * self.var_arc.sqrt() {
                let w = self.slice_width_at(z);
                win[nw] = (y - half(w), y + half(w), w);
                nw += 1;
            }
        }
        // A line with no crossing within the arc's reach (beyond the curve's turning point
        // in s, or crossing only far out along the arms) has its mass near the turning
        // point, on a scale set by the curvature there (the distance to the curve grows
        // like Δy²/2R): a window over the arc's extent, spaced by that scale.
        if nw == 0
            && let Some((_, y, w)) = self.turning_point(quad.half_width)
        {
            let half = quad.half_width * self.var_arc.sqrt();
            win[nw] = (y - half, y + half, w);
            nw += 1;
        }
        // Always also around the straight version's mean: without it, mass away from the
        // crossings is missed (measured: 2e-3 of the curve's range).
        let w = straight_width;
        win[nw] = (straight - half(w), straight + half(w), w);
        nw += 1;
        // The component's constant log α_i p normalizer is added once, below.
        let sum = integrate_windows(&mut win[..nw], quad, |y, exponents| {
            kernel.exponents(&Vector2::new(x, y), exponents)
        });
        if sum.log_scale.is_finite() {
            (sum.log_scale + self.log_norm(), sum.mass, sum.first)
        } else {
            (f64::NEG_INFINITY, 0.0, 0.0)
        }
    }

    /// An upper bound on log of the part [`Sgm::conditional_part`] integrates on the line at
    /// `x`, valid on the whole line. A foot with |l_a| ≥ L = `BOUND_REACH` σ̄_1^½ contributes at
    /// most e^(−L²/2σ̄_1); one with |l_a| < L has |z| ≤ |l_a| < L (the arc is longer than its
    /// chord), so its input lies in the range [s_lo, s_hi] of the axis over |z| ≤ L, and its l_b
    /// is at least the line's distance d to that range. With at most 3 feet, eq. 17's kernel is
    /// at most 3 e^(−min(d²/2σ̄_2, L²/2σ̄_1)), and the trapezoid sum at most that times the
    /// windows' length.
    fn part_bound(&self, x: f64, quad: &Quadrature) -> f64 {
        let reach = BOUND_REACH * self.var_arc.sqrt();
        let (q00, q10) = (self.q[(0, 0)], self.q[(1, 0)]);
        let input = |z: f64| self.t[0] + q00 * z + q10 * (self.a * z * z + self.b);
        let (mut lo, mut hi) = (
            input(-reach).min(input(reach)),
            input(-reach).max(input(reach)),
        );
        let denom = 2.0 * self.a * q10;
        if denom != 0.0 {
            let z = -q00 / denom;
            if z.abs() < reach {
                (lo, hi) = (lo.min(input(z)), hi.max(input(z)));
            }
        }
        let d = (lo - x).max(x - hi).max(0.0);
        let exponent = (0.5 * d * d / self.var_normal).min(0.5 * BOUND_REACH * BOUND_REACH);
        let straight_width = self.slice_width_at(0.0);
        // Two crossing windows (local widths at most max(σ̄_1, σ̄_2)^½) or the turning-point
        // window (σ̄_1^½), and the straight one.
        let widest = self.var_arc.max(self.var_normal).sqrt();
        let length = 2.0 * quad.half_width * (2.0 * widest + straight_width);
        self.log_norm() + 3f64.ln() + length.ln() - exponent
    }

    /// The curved axis' point of extreme input s (vertical tangent), if it carries mass (arc
    /// length within `half_width` σ̄_1^½ of the vertex): its input and output (x, y) and the width of the
    /// density along vertical lines just beyond it, √(2R σ̄_2^½) for the radius of curvature R
    /// there (at least σ̄_2^½, at most σ̄_1^½).
    fn turning_point(&self, half_width: f64) -> Option<(f64, f64, f64)> {
        let (q00, q01, q10, q11) = (
            self.q[(0, 0)],
            self.q[(0, 1)],
            self.q[(1, 0)],
            self.q[(1, 1)],
        );
        // ds/dz = q00 + 2 a q10 z = 0.
        let denom = 2.0 * self.a * q10;
        if denom.abs() < 1e-300 {
            return None;
        }
        let z = -q00 / denom;
        // Also false for a non-finite arc length.
        let carries_mass = arc_length(self.a, z).abs() < half_width * self.var_arc.sqrt();
        if !carries_mass {
            return None;
        }
        let c2 = self.a * z * z + self.b;
        let (x, y) = (
            self.t[0] + q00 * z + q10 * c2,
            self.t[1] + q01 * z + q11 * c2,
        );
        let slope2 = 4.0 * self.a * self.a * z * z;
        let radius = (1.0 + slope2).powf(1.5) / (2.0 * self.a.abs());
        let sn = self.var_normal.sqrt();
        let w = (2.0 * radius * sn)
            .sqrt()
            .clamp(sn, self.var_arc.sqrt().max(sn));
        Some((x, y, w))
    }

    /// Width of the density along a vertical line through the axis point with foot parameter z:
    /// the slice √(σ̄1 σ̄2 / Σ_ss) of the Gaussian that is straight along the local tangent, Σ_ss
    /// its input variance. At z = 0 it is the straight (a = 0) version's GMR conditional width.
    fn slice_width_at(&self, z: f64) -> f64 {
        let slope = 2.0 * self.a * z;
        let len2 = 1.0 + slope * slope;
        // Input (s) components of the unit tangent and normal, mapped by Qᵀ.
        let tangent_s = self.q[(0, 0)] + self.q[(1, 0)] * slope;
        let normal_s = self.q[(1, 0)] - self.q[(0, 0)] * slope;
        let sss =
            (tangent_s * tangent_s * self.var_arc + normal_s * normal_s * self.var_normal) / len2;
        (self.var_arc * self.var_normal / sss.max(1e-300)).sqrt()
    }
}

/// Options of the FGMM fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FgmmOptions {
    /// Fuzzy EM options: components, seed, `restarts` k-means++ starts tried besides the GMM
    /// start, iteration limit, tolerance, variance floor.
    pub em: EmOptions,
    /// Fuzziness exponent m > 1 of the memberships (2 makes them the usual posteriors).
    pub fuzziness: f64,
    /// How the fuzzy EM starts.
    pub init: FgmmInit,
    /// Restarts of the initializing GMM (the GMM row's, [`EmOptions::default`]).
    pub gmm_restarts: usize,
    /// Convergence tolerance of the initializing GMM (per point; the GMM row's).
    pub gmm_tol: f64,
    /// How the kept candidate is chosen.
    pub selection: FgmmSelection,
}

/// The objective that picks the kept candidate among the fit's starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FgmmSelection {
    /// The conditional log-likelihood Σ log p(f | s) (the default; see
    /// [`Fgmm::conditional_log_likelihood`]).
    #[default]
    Conditional,
    /// The joint log-likelihood of eq. 17, the fuzzy EM's own objective (the paper's fit).
    Joint,
}

/// Initialization of the FGMM's fuzzy EM.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FgmmInit {
    /// From the best of `gmm_restarts` GMM fits, and from `em.restarts` k-means++ hard
    /// assignments; the GMM itself (straight components) is a candidate too, so the fit never
    /// ends below it in the selection objective (the default).
    Gmm,
    /// From `em.restarts` k-means++ hard assignments only.
    KMeans,
}

impl Default for FgmmOptions {
    fn default() -> Self {
        let gmm = EmOptions::default();
        Self {
            // The GMM start alone: k-means++ starts never gave a better reproduction on the
            // shipped real demonstrations, and on a single clean one won the objective with a
            // worse one (BENCHMARKS.md, "FGMM on real demonstrations").
            em: EmOptions {
                restarts: 1,
                max_iter: 50,
                tol: 1e-5,
                ..gmm
            },
            fuzziness: 2.0,
            init: FgmmInit::Gmm,
            gmm_restarts: gmm.restarts,
            gmm_tol: gmm.tol,
            selection: FgmmSelection::Conditional,
        }
    }
}

/// Which candidate of the fit was kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FgmmStart {
    /// The initializing GMM unchanged (straight components): no curved fit did better.
    StraightGmm,
    /// Fuzzy EM from the GMM.
    Gmm,
    /// Fuzzy EM from the k-th k-means++ assignment.
    KMeans(usize),
}

/// A fitted FGMM.
#[derive(Debug, Clone, PartialEq)]
pub struct Fgmm {
    /// Components in standardized coordinates.
    pub components: Vec<Sgm>,
    /// The standardization of the training data.
    pub standardizer: Standardizer,
    /// Data-space log-likelihood Σ_t log Σ_i α_i p(o_t|θ_i) with eq. 17.
    pub log_likelihood: f64,
    /// The selection objective Σ_t log p(f_t | s_t) ([`Fgmm::conditional_log_likelihood`]).
    pub conditional_log_likelihood: f64,
    /// Which candidate was kept.
    pub start: FgmmStart,
    /// Iterations of the kept run.
    pub iterations: usize,
    /// Iterations whose M-step would have lowered the likelihood and were rejected (the run then
    /// stops): the fuzzy M-step is not an exact maximizer.
    pub rejected_steps: usize,
    /// Steps refused over all runs because they made a component degenerate
    /// ([`degeneracy`]): the run stopped at the iterate before.
    pub degenerate_steps: usize,
    /// E[f | s] at each distinct s of the training data (ascending), as computed for the
    /// selection; [`Fgmm::regress_conditional_mean`] reuses it.
    training_slices: Vec<(f64, f64)>,
}

/// A candidate's conditional log-likelihood and its E[f | s] at the training inputs.
type KnownSlices = (f64, Vec<(f64, f64)>);

/// One fuzzy EM run's outcome: components, standardized likelihood trace, rejected and
/// degenerate steps.
struct Run {
    comps: Vec<Sgm>,
    trace: Vec<f64>,
    rejected: usize,
    degenerate: usize,
}

impl Fgmm {
    /// Fits by fuzzy EM from the starts of `opts.init` and keeps the candidate with the highest
    /// conditional log-likelihood (see [`Fgmm::conditional_log_likelihood`] for why that and not
    /// the joint one).
    pub fn fit(points: &[Point], opts: &FgmmOptions) -> Result<Fgmm, MotionError> {
        Ok(Self::fit_traced(points, opts)?.0)
    }

    /// As [`Fgmm::fit`], also returning the data-space log-likelihood after each accepted
    /// iteration of the kept run (just the start's for [`FgmmStart::StraightGmm`]).
    ///
    /// Each iteration: E-step memberships u_it = 1/Σ_k (D_it/D_kt)^{1/(m−1)} with dissimilarity
    /// D_it = 1/(α_i p(o_t|θ_i)); M-step per component with weights u_it^m: PCA (eq. 13), weighted
    /// LS parabola (eq. 14), feet, and the variances of l_a and l_b (foot-responsibility weighted);
    /// α_i = Σ_t u_it / n. The M-step is a heuristic (no closed-form maximizer of eq. 17 exists),
    /// so a step that would lower the likelihood is rejected and the run ends: the recorded
    /// likelihood is monotone by this safeguard, not by an EM theorem. A step that makes a
    /// component degenerate ([`degeneracy`]) ends the run the same way.
    pub fn fit_traced(
        points: &[Point],
        opts: &FgmmOptions,
    ) -> Result<(Fgmm, Vec<f64>), MotionError> {
        opts.em.validate()?;
        if !(opts.fuzziness.is_finite() && opts.fuzziness > 1.0 && opts.fuzziness <= 10.0) {
            return Err(MotionError::InvalidParam {
                field: "fuzziness",
                value: opts.fuzziness,
                allowed: "in (1, 10]",
            });
        }
        check_data(points, opts.em.components)?;
        let st = Standardizer::fit_isotropic(points);
        let z: Vec<Vector2<f64>> = points.iter().map(|p| st.forward(p)).collect();
        let mut rng = SplitMix64::new(opts.em.seed);
        let mut ws = Workspace::new(z.len(), opts.em.components);
        let jac = st.log_jacobian() * points.len() as f64;
        // (start, run, its conditional log-likelihood and regression where known in closed
        // form: the straight GMM's, eq. 10–12)
        let mut candidates: Vec<(FgmmStart, Run, Option<KnownSlices>)> = Vec::new();
        if opts.init == FgmmInit::Gmm {
            let g = Gmm::fit(
                points,
                &EmOptions {
                    components: opts.em.components,
                    seed: opts.em.seed,
                    restarts: opts.gmm_restarts,
                    tol: opts.gmm_tol,
                    var_floor: opts.em.var_floor,
                    ..EmOptions::default()
                },
            )?;
            let straight = straight_components(&g, &st, opts.em.var_floor);
            candidates.push((
                FgmmStart::StraightGmm,
                Run {
                    trace: vec![g.log_likelihood - jac],
                    comps: straight.clone(),
                    rejected: 0,
                    degenerate: 0,
                },
                Some((
                    g.conditional_log_likelihood(points),
                    distinct_inputs(points)
                        .into_iter()
                        .map(|s| (s, g.regress(s)))
                        .collect(),
                )),
            ));
            candidates.push((
                FgmmStart::Gmm,
                fuzzy_em(&z, Start::Components(straight), opts, &mut ws),
                None,
            ));
        }
        let kmeans_starts = match opts.init {
            FgmmInit::Gmm => opts.em.restarts - 1,
            FgmmInit::KMeans => opts.em.restarts,
        };
        for r in 0..kmeans_starts {
            let assign = kmeans_pp(&z, opts.em.components, &mut rng);
            candidates.push((
                FgmmStart::KMeans(r),
                fuzzy_em(&z, Start::Assign(assign), opts, &mut ws),
                None,
            ));
        }
        let degenerate_steps = candidates.iter().map(|(_, r, _)| r.degenerate).sum();
        let mut best: Option<Fgmm> = None;
        let mut best_trace = Vec::new();
        for (start, run, closed_form) in candidates {
            // A run whose very first M-step was degenerate has nothing sound to offer.
            if run.comps.is_empty() || degeneracy(&run.comps, z.len()).is_some() {
                continue;
            }
            let mut f = Fgmm {
                components: run.comps,
                standardizer: st,
                log_likelihood: run.trace.last().map_or(f64::NEG_INFINITY, |l| l + jac),
                conditional_log_likelihood: f64::NEG_INFINITY,
                start,
                iterations: run.trace.len(),
                rejected_steps: run.rejected,
                degenerate_steps,
                training_slices: Vec::new(),
            };
            match closed_form {
                Some(known) => (f.conditional_log_likelihood, f.training_slices) = known,
                None => {
                    (f.conditional_log_likelihood, f.training_slices) =
                        f.conditional_slices(points);
                }
            }
            let key = |f: &Fgmm| match opts.selection {
                FgmmSelection::Conditional => f.conditional_log_likelihood,
                FgmmSelection::Joint => f.log_likelihood,
            };
            if best
                .as_ref()
                .is_none_or(|b| key(&f) > key(b) || !key(b).is_finite())
            {
                best_trace = run.trace.iter().map(|l| l + jac).collect();
                best = Some(f);
            }
        }
        let best = best.ok_or_else(|| {
            MotionError::Degenerate(format!(
                "every FGMM({}) start ended in a degenerate component",
                opts.em.components
            ))
        })?;
        Ok((best, best_trace))
    }

    /// Data-space log-likelihood of `points` under eq. 17.
    pub fn log_likelihood(&self, points: &[Point]) -> f64 {
        let jac = self.standardizer.log_jacobian();
        let mut lp = vec![0.0; self.components.len()];
        points
            .iter()
            .map(|p| {
                let o = self.standardizer.forward(p);
                for (l, c) in lp.iter_mut().zip(&self.components) {
                    *l = c.log_weighted_density(&o);
                }
                log_sum_exp(&lp) + jac
            })
            .sum()
    }

    /// FGMM regression F̄_R(s) (eq. 21): the components' curved axes y_ci(s) (eq. 19) weighted by
    /// β_ci(s) (eq. 20), the normalized α_i-weighted arc-length Gaussians G(l_a | 0, σ̄_1i) at the
    /// axis' crossings with the vertical line at s. A component whose axis misses that line gets no
    /// weight; if every component misses it, their straight principal axes are used instead.
    pub fn regress(&self, s: f64) -> f64 {
        let st = &self.standardizer;
        let x = (s - st.mean[0]) / st.scale[0];
        let mut logw = [f64::NEG_INFINITY; 128];
        let mut ys = [0.0; 128];
        let mut n = 0;
        let mut hits = [(0.0, 0.0); 2];
        for c in &self.components {
            let m = c.axis_at(x, &mut hits);
            for &(y, la) in &hits[..m] {
                if n < logw.len() {
                    logw[n] = c.weight.ln()
                        - 0.5 * la * la / c.var_arc
                        - 0.5 * (std::f64::consts::TAU * c.var_arc).ln();
                    ys[n] = y;
                    n += 1;
                }
            }
        }
        if n == 0 || log_sum_exp(&logw[..n]) == f64::NEG_INFINITY {
            n = 0;
            for c in &self.components {
                let straight = Sgm {
                    a: 0.0,
                    b: 0.0,
                    ..*c
                };
                let m = straight.axis_at(x, &mut hits);
                for &(y, la) in &hits[..m] {
                    logw[n] = c.weight.ln()
                        - 0.5 * la * la / c.var_arc
                        - 0.5 * (std::f64::consts::TAU * c.var_arc).ln();
                    ys[n] = y;
                    n += 1;
                }
            }
        }
        if n == 0 {
            // Every axis vertical: the weighted mean output.
            let y = self
                .components
                .iter()
                .map(|c| c.weight * c.t[1])
                .sum::<f64>();
            return st.mean[1] + st.scale[1] * y;
        }
        let norm = log_sum_exp(&logw[..n]);
        let y: f64 = (0..n).map(|j| (logw[j] - norm).exp() * ys[j]).sum();
        st.mean[1] + st.scale[1] * y
    }

    /// Conditional mean E[f | s] under the fitted mixture density (eq. 17), by quadrature along
    /// the vertical line at s: Σ_i α_i ∫ f p_i(s, f) df / Σ_i α_i ∫ p_i(s, f) df. For straight
    /// components this is exactly GMR (eq. 10–12); eq. 18–21 approximate it by the curved axes.
    ///
    /// Accuracy: where eq. 17 is smooth along the line the trapezoid rule is spectrally accurate
    /// (4e-8 of the curve's range on the shipped demonstrations, tested). Eq. 17 sums over all
    /// feet, and where the line crosses the parabola's evolute two feet appear at once: the
    /// density jumps there and the rule is only first-order. That matters only for components
    /// both wide across the axis and strongly curved (σ̄_2^½ comparable to the radius of
    /// curvature 1/(2|a|)): measured up to 1e-2 (standardized units) on random such components.
    pub fn regress_conditional_mean(&self, s: f64) -> f64 {
        // The fit computed it already at every input of its training data.
        if let Ok(i) = self
            .training_slices
            .binary_search_by(|(t, _)| t.total_cmp(&s))
        {
            return self.training_slices[i].1;
        }
        self.conditional_mean_with(s, &QUADRATURE)
    }

    /// [`Fgmm::regress_conditional_mean`] on a given quadrature grid.
    fn conditional_mean_with(&self, s: f64, quad: &Quadrature) -> f64 {
        let st = &self.standardizer;
        let x = (s - st.mean[0]) / st.scale[0];
        match self.slice(x, quad) {
            Some((_, y)) => st.mean[1] + st.scale[1] * y,
            None => self.regress(s),
        }
    }

    /// The mixture on the vertical line at standardized input `x`: (log Σ_i α_i ∫ p_i df, the
    /// conditional mean in standardized units), None where no component has mass there.
    fn slice(&self, x: f64, quad: &Quadrature) -> Option<(f64, f64)> {
        // Each component's ∫ p_i df and ∫ f p_i df on its own grid (trapezoid): windows around
        // each crossing of its axis with the line, where a thin component's mass sits, and around
        // its straight version's conditional mean. Kept as (log scale, mass, first moment).
        let mut parts = [(f64::NEG_INFINITY, 0.0, 0.0); 64];
        // Components in decreasing order of an upper bound on their part ([`Sgm::part_bound`]):
        // once a bound is e^SKIP_MARGIN below the largest part evaluated, that component and
        // all after it add less than the sum's rounding and are not integrated (on the shipped
        // fits, a thin component's far lines).
        let k = self.components.len().min(64);
        let mut bounds = [f64::NEG_INFINITY; 64];
        for (b, c) in bounds.iter_mut().zip(&self.components) {
            *b = c.part_bound(x, quad);
        }
        let mut order: [usize; 64] = std::array::from_fn(|i| i);
        order[..k].sort_by(|&i, &j| bounds[j].total_cmp(&bounds[i]));
        let mut largest = f64::NEG_INFINITY;
        for &i in &order[..k] {
            if bounds[i] < largest - SKIP_MARGIN {
                break;
            }
            parts[i] = self.components[i].conditional_part(x, quad);
            largest = largest.max(parts[i].0 + parts[i].1.ln());
        }
        let top = parts[..k]
            .iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return None;
        }
        let (mut mass, mut first) = (0.0, 0.0);
        for &(m, ms, fs) in &parts[..k] {
            let sc = (m - top).exp();
            mass += sc * ms;
            first += sc * fs;
        }
        (mass > 0.0).then(|| (top + mass.ln(), first / mass))
    }

    /// Conditional log-likelihood Σ_t log p(f_t | s_t) of `points` under eq. 17, each slice
    /// normalized by quadrature (data space). Regression is judged by it rather than by the joint
    /// likelihood, which also rewards modelling where the phases s lie (crowded near s = 0 by the
    /// canonical system) and the mass eq. 17's sum over feet adds where a component is strongly
    /// curved — neither says anything about f given s. Points sharing an s (every demonstration
    /// is sampled at the same phases) share one quadrature.
    pub fn conditional_log_likelihood(&self, points: &[Point]) -> f64 {
        self.conditional_slices(points).0
    }

    /// [`Fgmm::conditional_log_likelihood`] and E[f | s] (data units) at each distinct s of
    /// `points`, ascending in s.
    fn conditional_slices(&self, points: &[Point]) -> (f64, Vec<(f64, f64)>) {
        let st = &self.standardizer;
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&i, &j| points[i][0].total_cmp(&points[j][0]));
        let mut slices: Vec<(f64, f64)> = Vec::new();
        let mut log_mass = f64::NEG_INFINITY;
        let mut total = 0.0;
        let mut lp = vec![0.0; self.components.len()];
        for i in order {
            let p = &points[i];
            if slices.last().is_none_or(|&(s, _)| s != p[0]) {
                let x = (p[0] - st.mean[0]) / st.scale[0];
                let mean = match self.slice(x, &QUADRATURE) {
                    Some((m, y)) => {
                        log_mass = m;
                        st.mean[1] + st.scale[1] * y
                    }
                    None => {
                        log_mass = f64::NEG_INFINITY;
                        self.regress(p[0])
                    }
                };
                slices.push((p[0], mean));
            }
            let o = st.forward(p);
            for (l, c) in lp.iter_mut().zip(&self.components) {
                *l = c.log_weighted_density(&o);
            }
            total += log_sum_exp(&lp) - log_mass - st.scale[1].ln();
        }
        (total, slices)
    }

    /// Points of component `i`'s curved axis in the data space (eq. 19), for plotting: `n` points
    /// with arc-length parameter spanning ±3 σ̄_1.
    pub fn axis_curve(&self, i: usize, n: usize) -> Vec<Point> {
        let Some(c) = self.components.get(i) else {
            return Vec::new();
        };
        let st = &self.standardizer;
        let half = 3.0 * c.var_arc.sqrt();
        (0..n)
            .map(|k| {
                let la = -half + 2.0 * half * k as f64 / (n.max(2) - 1) as f64;
                // Invert the arc length by bisection-free Newton (dl/dz = √(1 + 4a²z²)).
                let mut z = la;
                for _ in 0..30 {
                    let g = arc_length(c.a, z) - la;
                    z -= g / (1.0 + 4.0 * c.a * c.a * z * z).sqrt();
                }
                let cp = Vector2::new(z, c.a * z * z + c.b);
                let o = c.q.transpose() * cp + c.t;
                [
                    st.mean[0] + st.scale[0] * o[0],
                    st.mean[1] + st.scale[1] * o[1],
                ]
            })
            .collect()
    }
}

/// The distinct inputs s of `points`, ascending.
fn distinct_inputs(points: &[Point]) -> Vec<f64> {
    let mut s: Vec<f64> = points.iter().map(|p| p[0]).collect();
    s.sort_by(f64::total_cmp);
    s.dedup();
    s
}

/// A GMM's components as straight generalized SGMs in the standardization `st`: T = μ, Q its
/// eigenvectors, a = b = 0, σ̄ the eigenvalues — eq. 17 then equals eq. 8.
fn straight_components(g: &Gmm, st: &Standardizer, floor: f64) -> Vec<Sgm> {
    g.components
        .iter()
        .map(|c| {
            let t = st.forward(&[c.mean[0], c.mean[1]]);
            let cov = c.cov / (st.scale[0] * st.scale[1]);
            let ([l1, l2], q) = eigen_sym2(&cov);
            Sgm {
                weight: c.weight,
                t,
                q,
                a: 0.0,
                b: 0.0,
                var_arc: l1.max(floor),
                var_normal: l2.max(floor),
            }
        })
        .collect()
}

impl Fgmm {
    /// The GMM `g` of `points` as an FGMM of straight components (the same density, eq. 17 = eq. 8).
    pub fn from_gmm(g: &Gmm, points: &[Point]) -> Fgmm {
        let st = Standardizer::fit_isotropic(points);
        let components = straight_components(g, &st, EmOptions::default().var_floor);
        let mut f = Fgmm {
            components,
            standardizer: st,
            log_likelihood: 0.0,
            conditional_log_likelihood: 0.0,
            start: FgmmStart::StraightGmm,
            iterations: 0,
            rejected_steps: 0,
            degenerate_steps: 0,
            training_slices: Vec::new(),
        };
        f.log_likelihood = f.log_likelihood(points);
        f.conditional_log_likelihood = f.conditional_log_likelihood(points);
        f
    }
}

/// Preallocated buffers of one fit.
struct Workspace {
    /// Memberships u per point and component.
    u: Vec<f64>,
    w: Vec<f64>,
    r: Vec<Vector2<f64>>,
    /// Feet of every point on every component's parabola from the latest M-step (per point and
    /// component), so the following E-step need not solve the cubics again.
    feet: Vec<Feet>,
}

/// (l_a, l_b²) of a point's feet on one parabola.
#[derive(Debug, Clone, Copy, Default)]
struct Feet {
    n: usize,
    la: [f64; 3],
    lb2: [f64; 3],
}

impl Feet {
    /// The point-dependent part of eq. 17 (see [`Kernel::log_kernel`]) with `(ia, inn)` =
    /// (1/(2σ̄_1), 1/(2σ̄_2)).
    #[inline]
    fn log_kernel(&self, (ia, inn): (f64, f64)) -> f64 {
        let mut terms = [f64::NEG_INFINITY; 3];
        for j in 0..self.n {
            terms[j] = -self.la[j] * self.la[j] * ia - self.lb2[j] * inn;
        }
        if self.n == 1 {
            terms[0]
        } else {
            log_sum_exp(&terms[..self.n])
        }
    }
}

impl Workspace {
    fn new(n: usize, k: usize) -> Self {
        Self {
            u: vec![0.0; n * k],
            w: vec![0.0; n],
            r: vec![Vector2::zeros(); n],
            feet: vec![Feet::default(); n * k],
        }
    }
}

/// E-step: fills `ws.u` and returns the log-likelihood.
fn e_step(z: &[Vector2<f64>], comps: &[Sgm], m: f64, ws: &mut Workspace) -> f64 {
    e_step_with(z, comps, m, ws, false)
}

/// E-step; with `cached` the feet stored by the M-step of these very components are reused.
fn e_step_with(z: &[Vector2<f64>], comps: &[Sgm], m: f64, ws: &mut Workspace, cached: bool) -> f64 {
    let k = comps.len();
    let mut ll = LogSum::default();
    let mut norms = [0.0; 64];
    for (nm, c) in norms.iter_mut().zip(comps) {
        *nm = c.log_norm();
    }
    let mut inverse_vars = [(0.0, 0.0); 64];
    for (iv, c) in inverse_vars.iter_mut().zip(comps) {
        *iv = (0.5 / c.var_arc, 0.5 / c.var_normal);
    }
    let kernels: Vec<Kernel> = if cached {
        Vec::new()
    } else {
        comps.iter().map(Kernel::new).collect()
    };
    for (t, o) in z.iter().enumerate() {
        // log(α_i p_i) first, turned into the memberships in place.
        let u = &mut ws.u[t * k..(t + 1) * k];
        for (i, (l, nm)) in u.iter_mut().zip(&norms).enumerate() {
            *l = nm
                + if cached {
                    ws.feet[t * k + i].log_kernel(inverse_vars[i])
                } else {
                    kernels[i].log_kernel(o)
                };
        }
        // u_i = 1/Σ_k (D_i/D_k)^{1/(m−1)} with D = 1/(α p): a softmax of lp/(m − 1), for m = 2
        // the posterior, computed with the likelihood's own exponentials.
        if m == 2.0 {
            ll.add(softmax_in_place(u));
        } else {
            ll.add((log_sum_exp(u), 1.0));
            u.iter_mut().for_each(|v| *v /= m - 1.0);
            softmax_in_place(u);
        }
    }
    ll.total()
}

/// Rotations tried besides the principal directions when orienting a component's parabola.
const ORIENTATIONS: usize = 24;

/// Weighted central moments Σ w dxⁱ dyʲ (i + j ≤ 4) of points about a centre: all the weighted LS
/// parabola (eq. 14) needs in any rotated frame, so each candidate orientation costs a few
/// products instead of two passes over the points.
struct PlaneMoments {
    /// `m[i][j]` = Σ w dxⁱ dyʲ.
    m: [[f64; 5]; 5],
}

impl PlaneMoments {
    fn new(z: &[Vector2<f64>], w: &[f64], centre: &Vector2<f64>) -> Self {
        let mut m = [[0.0; 5]; 5];
        for (p, &wi) in z.iter().zip(w) {
            let d = p - centre;
            let mut wx = wi;
            for (i, row) in m.iter_mut().enumerate() {
                let mut v = wx;
                for cell in row.iter_mut().take(5 - i) {
                    *cell += v;
                    v *= d[1];
                }
                wx *= d[0];
            }
        }
        Self { m }
    }

    /// Weighted LS parabola r2 = a r1² + b (eq. 14) of the points r = Q(o − T): (a, b,
    /// Σ w residual²). A flat fit (|a| < [`FLAT_CURVATURE`]) becomes the straight axis a = 0.
    fn fit_parabola(&self, q: &Matrix2<f64>) -> (f64, f64, f64) {
        let m = &self.m;
        // r1 = α dx + β dy, r2 = γ dx + δ dy; the sums below are their binomial expansions.
        let (al, be, ga, de) = (q[(0, 0)], q[(0, 1)], q[(1, 0)], q[(1, 1)]);
        let s0 = m[0][0];
        let s2 = al * al * m[2][0] + 2.0 * al * be * m[1][1] + be * be * m[0][2];
        let s4 = al.powi(4) * m[4][0]
            + 4.0 * al.powi(3) * be * m[3][1]
            + 6.0 * al * al * be * be * m[2][2]
            + 4.0 * al * be.powi(3) * m[1][3]
            + be.powi(4) * m[0][4];
        let sy = ga * m[1][0] + de * m[0][1];
        let s2y = al * al * ga * m[3][0]
            + (al * al * de + 2.0 * al * be * ga) * m[2][1]
            + (2.0 * al * be * de + be * be * ga) * m[1][2]
            + be * be * de * m[0][3];
        let syy = ga * ga * m[2][0] + 2.0 * ga * de * m[1][1] + de * de * m[0][2];
        let det = s4 * s0 - s2 * s2;
        let (mut a, mut b) = if det > 1e-12 * s4 * s0 {
            ((s2y * s0 - s2 * sy) / det, (s4 * sy - s2 * s2y) / det)
        } else {
            (0.0, sy / s0)
        };
        if a.abs() < FLAT_CURVATURE || !a.is_finite() {
            a = 0.0;
            b = sy / s0;
        }
        // Σ w (r2 − a r1² − b)² expanded; rounding can leave a tiny negative for a perfect fit.
        let resid = syy - 2.0 * a * s2y - 2.0 * b * sy + a * a * s4 + 2.0 * a * b * s2 + b * b * s0;
        (a, b, resid.max(0.0))
    }
}

/// M-step of component `i` from weights `ws.w`; `prev` supplies the variances that weight the
/// feet (None: the nearest foot).
fn m_step_component(
    z: &[Vector2<f64>],
    ws: &mut Workspace,
    (index, k): (usize, usize),
    prev: Option<&Sgm>,
    full_search: bool,
    floor: f64,
) -> Option<Sgm> {
    let sw: f64 = ws.w.iter().sum();
    if sw <= 1e-12 {
        return None;
    }
    let (t, cov, _) = weighted_moments(z, &ws.w);
    let (_, q_pca) = eigen_sym2(&cov);
    // Eq. 13–14. Which direction carries the parabola's r1 is chosen by the smallest weighted LS
    // residual among both principal directions and a grid of rotations: when the two eigenvalues
    // are nearly equal (after standardization, or for a symmetric arc) the eigenvectors are
    // arbitrary and say nothing about the curve's orientation.
    let swapped = Matrix2::new(q_pca[(1, 0)], q_pca[(1, 1)], q_pca[(0, 0)], q_pca[(0, 1)]);
    let mut best: Option<(f64, Matrix2<f64>, f64, f64)> = None;
    let grid = (0..ORIENTATIONS).map(|k| {
        let th = std::f64::consts::PI * k as f64 / ORIENTATIONS as f64;
        let (sn, cs) = th.sin_cos();
        Matrix2::new(cs, sn, -sn, cs)
    });
    // After the first iteration the orientation only needs tracking: the principal directions and
    // the previous rotation are candidates, the full grid is searched once.
    let previous = prev.map(|p| p.q);
    let candidates: Vec<Matrix2<f64>> = match previous {
        Some(pq) if !full_search => vec![q_pca, swapped, pq],
        Some(pq) => [q_pca, swapped, pq].into_iter().chain(grid).collect(),
        None => [q_pca, swapped].into_iter().chain(grid).collect(),
    };
    let moments = PlaneMoments::new(z, &ws.w, &t);
    for q in candidates {
        let (a, b, resid) = moments.fit_parabola(&q);
        if best.is_none_or(|bst| resid < bst.0 * (1.0 - 1e-9)) {
            best = Some((resid, q, a, b));
        }
    }
    let (_, q, a, b) = best?;
    for (p, r) in z.iter().zip(ws.r.iter_mut()) {
        *r = q * (p - t);
    }
    let mut c = Sgm {
        weight: 0.0,
        t,
        q,
        a,
        b,
        var_arc: 1.0,
        var_normal: 1.0,
    };
    // 1/(2σ̄) of the previous variances, which weight each point's feet.
    let (ia, inn) = prev.map_or((f64::NAN, f64::NAN), |p| {
        (0.5 / p.var_arc, 0.5 / p.var_normal)
    });
    let (mut sa, mut sn) = (0.0, 0.0);
    let mut zf = [0.0; 3];
    let axis = Parabola::new(a, b);
    for (t, (r, w)) in ws.r.iter().zip(&ws.w).enumerate() {
        let n = axis.feet(r[0], r[1], &mut zf);
        let mut la = [0.0; 3];
        let mut lb2 = [0.0; 3];
        let mut lw = [f64::NEG_INFINITY; 3];
        for j in 0..n {
            (la[j], lb2[j]) = axis.arc_and_normal2(zf[j], *r);
        }
        ws.feet[t * k + index] = Feet { n, la, lb2 };
        if ia.is_finite() {
            for j in 0..n {
                lw[j] = -la[j] * la[j] * ia - lb2[j] * inn;
            }
        } else {
            let j = (0..n)
                .min_by(|&i, &j| lb2[i].total_cmp(&lb2[j]))
                .unwrap_or(0);
            lw[j] = 0.0;
        }
        let norm = if n == 1 { lw[0] } else { log_sum_exp(&lw[..n]) };
        for j in 0..n {
            let rho = if n == 1 { 1.0 } else { (lw[j] - norm).exp() };
            sa += w * rho * la[j] * la[j];
            sn += w * rho * lb2[j];
        }
    }
    c.var_arc = (sa / sw).max(floor);
    c.var_normal = (sn / sw).max(floor);
    Some(c)
}

/// (θ, a, b) with Q = rotation by θ: a reflected Q (det −1) is turned into a rotation by
/// negating its second row, which negates r2 and therefore a and b.
fn canonical(c: &Sgm) -> (f64, f64, f64) {
    let det = c.q.determinant();
    let (a, b) = if det < 0.0 { (-c.a, -c.b) } else { (c.a, c.b) };
    (c.q[(0, 1)].atan2(c.q[(0, 0)]), a, b)
}

/// The component a fraction `h` of the way from `o` to `n` (angle, curvature, offset, centre,
/// variances and weight interpolated; the angle along the shorter way modulo π).
fn blend(o: &Sgm, n: &Sgm, h: f64) -> Sgm {
    let (t0, a0, b0) = canonical(o);
    let (mut t1, mut a1, mut b1) = canonical(n);
    // Rotating by π negates r1 (harmless) and r2 (negates a, b).
    while t1 - t0 > std::f64::consts::FRAC_PI_2 {
        t1 -= std::f64::consts::PI;
        (a1, b1) = (-a1, -b1);
    }
    while t1 - t0 < -std::f64::consts::FRAC_PI_2 {
        t1 += std::f64::consts::PI;
        (a1, b1) = (-a1, -b1);
    }
    let lerp = |x: f64, y: f64| x + h * (y - x);
    let th = lerp(t0, t1);
    let (sn, cs) = th.sin_cos();
    Sgm {
        weight: lerp(o.weight, n.weight),
        t: o.t + (n.t - o.t) * h,
        q: Matrix2::new(cs, sn, -sn, cs),
        a: lerp(a0, a1),
        b: lerp(b0, b1),
        var_arc: lerp(o.var_arc, n.var_arc),
        var_normal: lerp(o.var_normal, n.var_normal),
    }
}

/// Where a fuzzy EM run starts.
enum Start {
    /// Hard memberships (k-means++).
    Assign(Vec<usize>),
    /// Components (e.g. a converted GMM); their likelihood is the first trace entry.
    Components(Vec<Sgm>),
}

/// One fuzzy EM run (likelihood trace in standardized space).
fn fuzzy_em(z: &[Vector2<f64>], start: Start, opts: &FgmmOptions, ws: &mut Workspace) -> Run {
    let (n, k, m) = (z.len(), opts.em.components, opts.fuzziness);
    let mut comps: Vec<Sgm> = Vec::new();
    let mut trace = Vec::new();
    match start {
        Start::Assign(assign) => {
            ws.u.iter_mut().for_each(|u| *u = 0.0);
            for (t, a) in assign.iter().enumerate() {
                ws.u[t * k + a] = 1.0;
            }
        }
        Start::Components(c) => {
            trace.push(e_step(z, &c, m, ws));
            comps = c;
        }
    }
    let (mut rejected, mut degenerate) = (0, 0);
    for it in 0..opts.em.max_iter {
        let mut next = Vec::with_capacity(k);
        // The cached feet are valid only if every component came out of this M-step.
        let mut all_fresh = true;
        for i in 0..k {
            let mut su = 0.0;
            for t in 0..n {
                let u = ws.u[t * k + i];
                su += u;
                ws.w[t] = if m == 2.0 { u * u } else { u.powf(m) };
            }
            let prev = comps.get(i);
            match m_step_component(z, ws, (i, k), prev, it == 0, opts.em.var_floor) {
                Some(mut c) => {
                    c.weight = (su / n as f64).max(1e-300);
                    next.push(c);
                }
                None => {
                    all_fresh = false;
                    next.push(Sgm {
                        weight: 1e-300,
                        ..prev.copied().unwrap_or(Sgm::UNIT)
                    })
                }
            }
        }
        let wsum: f64 = next.iter().map(|c| c.weight).sum();
        next.iter_mut().for_each(|c| c.weight /= wsum);
        let saved_u = if it > 0 { Some(ws.u.clone()) } else { None };
        let mut ll = e_step_with(z, &next, m, ws, all_fresh);
        if let Some(&prev) = trace.last() {
            // The heuristic M-step overshot: halve the step in parameter space (a generalized-EM
            // line search) before giving up.
            let mut h = 0.5;
            while ll < prev && h > 0.1 && comps.len() == next.len() {
                let cand: Vec<Sgm> = comps
                    .iter()
                    .zip(&next)
                    .map(|(o, nw)| blend(o, nw, h))
                    .collect();
                ll = e_step(z, &cand, m, ws);
                next = cand;
                h *= 0.5;
            }
            let degenerate_step = ll >= prev && degeneracy(&next, n).is_some();
            if ll < prev || degenerate_step {
                if degenerate_step {
                    degenerate += 1;
                } else {
                    rejected += 1;
                }
                if let Some(u) = saved_u {
                    ws.u = u;
                }
                break;
            }
            comps = next;
            trace.push(ll);
            if ll - prev < opts.em.tol * n as f64 {
                break;
            }
        } else {
            comps = next;
            trace.push(ll);
        }
    }
    Run {
        comps,
        trace,
        rejected,
        degenerate,
    }
}

/// Fewest points a component may hold (Σ_t u_it): below it, it has collapsed onto a few points.
const MIN_COMPONENT_POINTS: f64 = 10.0;

/// Why a set of components cannot serve regression of f over s. (A parabola fitted across the
/// data's turning point is not refused here: such components fit the curved ends of real
/// demonstrations well, and where one hurts the regression, its conditional likelihood is the
/// lower and the selection drops it — BENCHMARKS.md, "FGMM on real demonstrations".)
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Degeneracy {
    /// Component i holds fewer than `MIN_COMPONENT_POINTS` points: it has collapsed onto a few
    /// points, its variances fall to the floor and its likelihood grows without bound.
    Collapsed(usize),
}

/// The first degenerate component of `comps` fitted to `n` points, if any.
pub fn degeneracy(comps: &[Sgm], n: usize) -> Option<Degeneracy> {
    comps.iter().enumerate().find_map(|(i, c)| {
        if c.weight * (n as f64) < MIN_COMPONENT_POINTS {
            Some(Degeneracy::Collapsed(i))
        } else {
            None
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mixture::Standardizer;

    /// An FGMM of given components, not fitted (its figures zero).
    fn unfitted(components: Vec<Sgm>, standardizer: Standardizer) -> Fgmm {
        Fgmm {
            components,
            standardizer,
            log_likelihood: 0.0,
            conditional_log_likelihood: 0.0,
            start: FgmmStart::Gmm,
            iterations: 0,
            rejected_steps: 0,
            degenerate_steps: 0,
            training_slices: Vec::new(),
        }
    }

    /// The identity standardization.
    fn unit() -> Standardizer {
        Standardizer {
            mean: [0.0, 0.0],
            scale: [1.0, 1.0],
        }
    }

    #[test]
    fn feet_are_the_nearest_points() {
        let mut r = SplitMix64::new(11);
        for _ in 0..2000 {
            let (a, b) = (r.uniform(-3.0, 3.0), r.uniform(-1.0, 1.0));
            let (r1, r2) = (r.uniform(-2.0, 2.0), r.uniform(-2.0, 2.0));
            let mut z = [0.0; 3];
            let n = feet(a, b, r1, r2, &mut z);
            let d2 = |x: f64| (x - r1).powi(2) + (a * x * x + b - r2).powi(2);
            for j in 0..n {
                let g = 2.0 * a * a * z[j].powi(3) + (1.0 - 2.0 * a * r2 + 2.0 * a * b) * z[j] - r1;
                assert!(
                    g.abs() < 1e-8 * (1.0 + r1.abs() + a * a),
                    "root residual {g}"
                );
            }
            let best = (0..n).map(|j| d2(z[j])).fold(f64::MAX, f64::min);
            // Dense scan: no point of the parabola is nearer than the best foot.
            for k in 0..=4000 {
                let x = -4.0 + 8.0 * k as f64 / 4000.0;
                assert!(d2(x) >= best - 1e-6, "a {a} b {b} r ({r1},{r2})");
            }
        }
    }

    #[test]
    fn arc_length_matches_quadrature() {
        // Both branches of the asinh (|2az| below and above 0.5) and the flat case.
        for &(a, z) in &[
            (0.5, 1.3),
            (-2.0, 0.7),
            (1e-9, 2.0),
            (3.0, -1.0),
            (0.1, 0.5),
            (0.25, 0.999),
            (0.25, 1.001),
            (-0.3, -0.2),
        ] {
            let n = 20000;
            let h = z / n as f64;
            let q: f64 = (0..n)
                .map(|i| (1.0 + 4.0 * a * a * (h * (i as f64 + 0.5)).powi(2)).sqrt() * h)
                .sum();
            assert!((arc_length(a, z) - q).abs() < 1e-6, "a {a} z {z}");
        }
    }

    #[test]
    fn parabola_from_moments_matches_the_direct_fit() {
        let mut r = SplitMix64::new(5);
        let pts: Vec<Vector2<f64>> = (0..400)
            .map(|_| {
                let x = r.uniform(-1.5, 1.5);
                Vector2::new(x, 0.8 * x * x - 0.3 + 0.05 * r.normal())
            })
            .collect();
        let w: Vec<f64> = (0..pts.len()).map(|_| r.uniform(0.0, 1.0)).collect();
        let sw: f64 = w.iter().sum();
        let t = pts
            .iter()
            .zip(&w)
            .map(|(p, w)| p * *w)
            .sum::<Vector2<f64>>()
            / sw;
        let moments = PlaneMoments::new(&pts, &w, &t);
        for k in 0..48 {
            let (sn, cs) = (0.13 * k as f64).sin_cos();
            // Rotations and reflections (det −1), as the orientation search tries both.
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let q = Matrix2::new(cs, sn, -sn * sign, cs * sign);
            // The two-pass weighted LS of eq. 14 in the rotated frame.
            let rs: Vec<Vector2<f64>> = pts.iter().map(|p| q * (p - t)).collect();
            let sum = |f: &dyn Fn(&Vector2<f64>) -> f64| -> f64 {
                rs.iter().zip(&w).map(|(r, w)| w * f(r)).sum()
            };
            let (s4, s2, s0) = (sum(&|r| r[0].powi(4)), sum(&|r| r[0].powi(2)), sw);
            let (s2y, sy) = (sum(&|r| r[0].powi(2) * r[1]), sum(&|r| r[1]));
            let det = s4 * s0 - s2 * s2;
            let (a, b) = ((s2y * s0 - s2 * sy) / det, (s4 * sy - s2 * s2y) / det);
            let resid = sum(&|r| (r[1] - a * r[0] * r[0] - b).powi(2));
            let (ma, mb, mres) = moments.fit_parabola(&q);
            assert!((ma - a).abs() < 1e-10 * (1.0 + a.abs()), "a {ma} vs {a}");
            assert!((mb - b).abs() < 1e-10 * (1.0 + b.abs()), "b {mb} vs {b}");
            assert!(
                (mres - resid).abs() < 1e-9 * sum(&|r| r[1] * r[1]),
                "residual {mres} vs {resid}"
            );
        }
    }

    #[test]
    fn asinh_matches_the_library_on_both_branches() {
        let mut u = 1e-12_f64;
        while u < 1e6 {
            for x in [u, -u] {
                let (got, want) = (asinh_with_root(x, (1.0 + x * x).sqrt()), x.asinh());
                assert!(
                    (got - want).abs() <= 6.0 * f64::EPSILON * want.abs(),
                    "{x}: {got} vs {want}"
                );
            }
            u *= 1.011;
        }
        assert_eq!(asinh_with_root(0.0, 1.0), 0.0);
    }

    #[test]
    fn cube_root_for_polishing_is_accurate() {
        // Magnitudes 1e-280 … 1e280 (every exponent residue mod 3, many mantissas), both signs.
        let mut m = 1e-280_f64;
        while m < 1e280 {
            for x in [m, -m] {
                let (got, want) = (cbrt_for_polishing(x), x.cbrt());
                assert!(
                    (got - want).abs() <= 1e-14 * want.abs(),
                    "{x}: {got} vs {want}"
                );
            }
            m *= 1.0137;
        }
        for x in [0.0, -0.0, 1e-300, -1e-310, 1e300, f64::INFINITY, f64::NAN] {
            let (got, want) = (cbrt_for_polishing(x), x.cbrt());
            assert!(got == want || (got.is_nan() && want.is_nan()), "{x}");
        }
    }

    #[test]
    fn windowed_trapezoid_integrates_a_gaussian_exactly() {
        // N(0.3, 0.2²) scaled by e^-700 (a log-density far below f64's range once exponentiated),
        // over overlapping windows of different widths and one disjoint window beyond its mass.
        let (mu, sd) = (0.3, 0.2);
        let exponents = |y: f64, out: &mut [f64; 3]| {
            out[0] = -700.0 - 0.5 * ((y - mu) / sd).powi(2);
            1
        };
        let mut windows = [(-1.5, 1.9, 0.2), (0.2, 0.6, 0.05), (5.0, 6.0, 0.5)];
        let sum = integrate_windows(&mut windows, &QUADRATURE, exponents);
        let mass = sum.mass * (sum.log_scale + 700.0).exp();
        let expect = sd * std::f64::consts::TAU.sqrt();
        assert!((mass - expect).abs() < 1e-12 * expect, "{mass} vs {expect}");
        assert!((sum.first / sum.mass - mu).abs() < 1e-12);
    }

    #[test]
    fn conditional_mean_quadrature_has_converged() {
        // The fitted FGMMs of the shipped-like demonstrations (curved and steep components)
        // against a 30× finer grid over twice the windows.
        let demos = crate::synth::synth_demos(1, 5);
        let learned = crate::learning::learn(
            &demos,
            &crate::learning::LearnOptions {
                method: crate::learning::Method::Fgmm,
                components: 2,
                ..Default::default()
            },
        )
        .unwrap();
        let fine = Quadrature {
            spacing: 0.02,
            half_width: 16.0,
            max_intervals: 1 << 20,
        };
        for fit in &learned.fits {
            let crate::learning::Mixture::Fgmm(f) = &fit.mixture else {
                panic!("an FGMM fit");
            };
            let reference: Vec<f64> = fit
                .curve_s
                .iter()
                .map(|s| f.conditional_mean_with(*s, &fine))
                .collect();
            let range = reference.iter().copied().fold(f64::MIN, f64::max)
                - reference.iter().copied().fold(f64::MAX, f64::min);
            for (s, r) in fit.curve_s.iter().zip(&reference) {
                let err = (f.regress_conditional_mean(*s) - r).abs();
                assert!(err < 1e-7 * range, "{} s {s}: {err:e}", fit.name);
            }
        }
    }

    #[test]
    fn conditional_mean_beyond_the_turning_point_follows_the_curve() {
        // Beyond a strongly curved component's turning point no vertical line crosses its axis,
        // so the mass there sits near the turning point, which the quadrature must still find.
        let c = Sgm {
            weight: 1.0,
            t: Vector2::new(0.175, -0.687),
            q: Matrix2::new(0.9622, -0.2723, 0.2723, 0.9622),
            a: -1.157,
            b: -0.236,
            var_arc: 1.051,
            var_normal: 0.0287,
        };
        let f = unfitted(vec![c], unit());
        let kernel = Kernel::new(&c);
        let mut beyond = 0;
        for i in 0..12 {
            let s = 0.85 + 0.12 * i as f64;
            let mut crossings = [(0.0, 0.0, 0.0); 2];
            if c.axis_crossings(s, &mut crossings) == 0 {
                beyond += 1;
            }
            // Brute force: a dense trapezoid over the whole line.
            let (lo, hi, n) = (-30.0, 30.0, 300_000);
            let h = (hi - lo) / n as f64;
            let (mut mass, mut first) = (0.0, 0.0);
            for k in 0..=n {
                let y = lo + h * k as f64;
                let p = kernel.log_kernel(&Vector2::new(s, y)).exp();
                mass += p;
                first += p * y;
            }
            let expect = first / mass;
            let got = f.regress_conditional_mean(s);
            assert!((got - expect).abs() < 1e-6, "s {s}: {got} vs {expect}");
        }
        assert!(beyond >= 10, "the lines must lie beyond the turning point");
    }

    #[test]
    fn part_bound_holds() {
        // The bound that lets the regression skip a component is never below the part the
        // quadrature integrates, on lines near and far, beyond the turning point or not.
        let mut r = SplitMix64::new(9);
        let mut far = 0;
        for _ in 0..400 {
            let (sn, cs) = r.uniform(0.0, std::f64::consts::PI).sin_cos();
            let var_arc = r.uniform(0.01, 1.5_f64).powi(2);
            let c = Sgm {
                weight: r.uniform(0.05, 1.0),
                t: Vector2::new(r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0)),
                q: Matrix2::new(cs, sn, -sn, cs),
                a: r.uniform(-2.0, 2.0),
                b: r.uniform(-0.3, 0.3),
                var_arc,
                var_normal: var_arc * r.uniform(0.001, 2.0),
            };
            let x = r.uniform(-4.0, 4.0);
            let bound = c.part_bound(x, &QUADRATURE);
            let (log_scale, mass, _) = c.conditional_part(x, &QUADRATURE);
            let log_part = log_scale + mass.ln();
            assert!(
                log_part <= bound + 1e-9,
                "{c:?} x {x}: {log_part} > {bound}"
            );
            if bound < c.log_norm() - SKIP_MARGIN {
                far += 1;
            }
        }
        assert!(far > 20, "only {far} lines far enough to be skipped");
    }

    fn parabola_points(seed: u64, n: usize) -> Vec<Point> {
        let mut r = SplitMix64::new(seed);
        (0..n)
            .map(|_| {
                let s = r.uniform(0.0, 1.0);
                [s, 2.0 * (s - 0.5).powi(2) + 0.01 * r.normal()]
            })
            .collect()
    }

    #[test]
    fn one_component_beats_one_gaussian_on_a_parabola() {
        let pts = parabola_points(3, 500);
        let f = Fgmm::fit(
            &pts,
            &FgmmOptions {
                em: EmOptions {
                    components: 1,
                    ..FgmmOptions::default().em
                },
                ..Default::default()
            },
        )
        .unwrap();
        let g = Gmm::fit(
            &pts,
            &EmOptions {
                components: 1,
                ..Default::default()
            },
        )
        .unwrap();
        println!(
            "{:?} iters {} rej {}",
            f.components, f.iterations, f.rejected_steps
        );
        assert!(
            f.log_likelihood > g.log_likelihood + 100.0,
            "fgmm {} gmm {}",
            f.log_likelihood,
            g.log_likelihood
        );
        assert!((f.log_likelihood - f.log_likelihood(&pts)).abs() < 1e-6 * f.log_likelihood.abs());
        // And its regression follows the curve.
        for k in 1..10 {
            let s = k as f64 / 10.0;
            assert!(
                (f.regress(s) - 2.0 * (s - 0.5).powi(2)).abs() < 0.01,
                "s {s}: {}",
                f.regress(s)
            );
        }
    }

    /// Points of a random mixture of `k` curved bundles over s ∈ [0, 1].
    fn random_mixture(r: &mut SplitMix64, k: usize, n: usize) -> Vec<Point> {
        let bundles: Vec<(f64, f64, f64, f64)> = (0..k)
            .map(|_| {
                (
                    r.uniform(-1.0, 1.0),
                    r.uniform(-2.0, 2.0),
                    r.uniform(-4.0, 4.0),
                    r.uniform(0.01, 0.2),
                )
            })
            .collect();
        (0..n)
            .map(|t| {
                let (c0, c1, c2, noise) = bundles[t % k];
                let s = r.next_f64();
                [s, c0 + c1 * s + c2 * (s - 0.5).powi(2) + noise * r.normal()]
            })
            .collect()
    }

    /// RMS over s ∈ [0.05, 0.95] of `regress(s)` against the generating `curve(s)`.
    fn curve_error(regress: impl Fn(f64) -> f64, curve: impl Fn(f64) -> f64) -> f64 {
        let n = 91;
        let sum: f64 = (0..n)
            .map(|i| 0.05 + 0.9 * i as f64 / (n - 1) as f64)
            .map(|s| (regress(s) - curve(s)).powi(2))
            .sum();
        (sum / n as f64).sqrt()
    }

    /// The claim FGMM is for: on one noisy curved bundle its regression is at most half as far
    /// from the generating curve as the GMM's of as many components, both fitted independently.
    fn closer_than_the_gmm(fgmm_error: f64, gmm_error: f64) -> Result<(), String> {
        if fgmm_error <= 0.5 * gmm_error {
            Ok(())
        } else {
            Err(format!("FGMM {fgmm_error:.4} vs GMM {gmm_error:.4}"))
        }
    }

    #[test]
    fn fgmm_regresses_a_curved_bundle_closer_than_the_gmm() {
        // Measured against the curve the points were drawn from, not against the GMM the fit
        // starts from: a fit that kept the straight GMM, or bent the wrong way, fails.
        let mut r = SplitMix64::new(77);
        let (cases, mut closer, mut broken_caught) = (16u64, 0, 0);
        for case in 0..cases {
            let (c0, c1) = (r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0));
            let c2 = r.uniform(2.0, 4.0) * if case % 2 == 0 { 1.0 } else { -1.0 };
            let curve = move |s: f64| c0 + c1 * s + c2 * (s - 0.5).powi(2);
            let pts: Vec<Point> = (0..240)
                .map(|_| {
                    let s = r.next_f64();
                    [s, curve(s) + 0.03 * r.normal()]
                })
                .collect();
            let em = EmOptions {
                components: 1,
                seed: case,
                ..Default::default()
            };
            let gmm = Gmm::fit(&pts, &em).unwrap();
            let f = Fgmm::fit(
                &pts,
                &FgmmOptions {
                    em: EmOptions {
                        seed: case,
                        components: 1,
                        ..FgmmOptions::default().em
                    },
                    ..Default::default()
                },
            )
            .unwrap();
            let eg = curve_error(|s| gmm.regress(s), curve);
            let ef = curve_error(|s| f.regress_conditional_mean(s), curve);
            // A deliberately broken fit, its components bent the other way: the check catches it.
            let flipped: Vec<Sgm> = f.components.iter().map(|c| Sgm { a: -c.a, ..*c }).collect();
            let broken = unfitted(flipped, f.standardizer);
            let eb = curve_error(|s| broken.regress_conditional_mean(s), curve);
            println!(
                "case {case}: c2 {c2:+.2}, GMM {eg:.4}, FGMM {ef:.4}, bent the other way {eb:.4}"
            );
            closer += usize::from(closer_than_the_gmm(ef, eg).is_ok());
            broken_caught += usize::from(closer_than_the_gmm(eb, eg).is_err());
        }
        println!("FGMM at most half the GMM's distance in {closer} of {cases} cases");
        assert!(3 * closer >= 2 * cases as usize, "only {closer} of {cases}");
        assert_eq!(
            broken_caught, cases as usize,
            "a wrongly bent fit passed the check"
        );
    }

    #[test]
    fn straight_fgmm_conditional_likelihood_is_the_gmm_closed_form() {
        let mut r = SplitMix64::new(3);
        let pts = random_mixture(&mut r, 2, 300);
        let g = Gmm::fit(&pts, &EmOptions::default()).unwrap();
        let f = Fgmm::from_gmm(&g, &pts);
        let (a, b) = (
            f.conditional_log_likelihood,
            g.conditional_log_likelihood(&pts),
        );
        assert!(
            (a - b).abs() < 1e-7 * b.abs(),
            "quadrature {a} closed form {b}"
        );
        assert!((f.log_likelihood - g.log_likelihood).abs() < 1e-7 * g.log_likelihood.abs());
    }

    #[test]
    fn a_component_collapsing_onto_a_few_points_is_refused() {
        // 300 points along a curve and 4 coincident outliers: a component that takes the
        // outliers has its variance at the floor and an unbounded likelihood. No kept fit may
        // hold such a component, whatever the seed.
        let mut r = SplitMix64::new(9);
        let mut pts: Vec<Point> = (0..300)
            .map(|_| {
                let s = r.next_f64();
                [s, (4.0 * s).sin() + 0.05 * r.normal()]
            })
            .collect();
        pts.extend([[0.5, 6.0]; 4]);
        let mut refused = 0;
        for seed in 0..8 {
            let opts = FgmmOptions {
                em: EmOptions {
                    components: 3,
                    seed,
                    ..FgmmOptions::default().em
                },
                ..Default::default()
            };
            match Fgmm::fit(&pts, &opts) {
                Ok(f) => {
                    assert_eq!(degeneracy(&f.components, pts.len()), None, "seed {seed}");
                    refused += f.degenerate_steps;
                }
                Err(e) => assert!(e.to_string().contains("degenerate"), "seed {seed}: {e}"),
            }
        }
        println!("degenerate steps refused over 8 seeds: {refused}");
        assert_eq!(
            degeneracy(
                &[Sgm {
                    weight: 4.0 / 304.0,
                    ..Sgm::UNIT
                }],
                304
            ),
            Some(Degeneracy::Collapsed(0))
        );
    }

    #[test]
    fn axis_regression_fallback_matches_brute_force() {
        // Two curved components whose axes both miss the vertical line at s (each parabola
        // turns before reaching it): eq. 20 falls back to the straight principal axes. Brute
        // force: each straight axis' crossing y and arc length l_a computed by hand, weighted by
        // α_i G(l_a | 0, σ̄_1i) normalized (eq. 20), with unequal σ̄_1 so the Gaussians'
        // normalizers matter.
        let comp = |t: [f64; 2], a: f64, var_arc: f64, weight: f64| Sgm {
            weight,
            t: Vector2::new(t[0], t[1]),
            // Rotation by 30°: r1 = q (o − t).
            q: {
                let (sn, cs) = (std::f64::consts::PI / 6.0).sin_cos();
                Matrix2::new(cs, sn, -sn, cs)
            },
            a,
            b: 0.0,
            var_arc,
            var_normal: 0.01,
        };
        let f = unfitted(
            vec![
                comp([0.0, 0.0], -3.0, 0.05, 0.4),
                comp([0.3, 0.5], -2.0, 0.4, 0.6),
            ],
            unit(),
        );
        let x = -2.5;
        let mut hits = [(0.0, 0.0); 2];
        for c in &f.components {
            assert_eq!(
                c.axis_at(x, &mut hits),
                0,
                "the curved axis must miss the line"
            );
        }
        let (mut num, mut den) = (0.0, 0.0);
        for c in &f.components {
            // Straight axis: o = t + z·(first row of q); crossing where o_s = x.
            let z = (x - c.t[0]) / c.q[(0, 0)];
            let y = c.t[1] + z * c.q[(0, 1)];
            let w = c.weight * (-0.5 * z * z / c.var_arc).exp()
                / (std::f64::consts::TAU * c.var_arc).sqrt();
            num += w * y;
            den += w;
        }
        let brute = num / den;
        assert!(
            (f.regress(x) - brute).abs() < 1e-12,
            "fallback {} brute force {brute}",
            f.regress(x)
        );
    }

    #[test]
    fn likelihood_trace_never_decreases() {
        let mut total_rejected = 0;
        for seed in 0..10 {
            let mut r = SplitMix64::new(seed + 50);
            let pts: Vec<Point> = (0..300)
                .map(|_| {
                    let s = r.next_f64();
                    [s, (6.0 * s).sin() + 0.05 * r.normal()]
                })
                .collect();
            for k in 1..=3 {
                let opts = FgmmOptions {
                    em: EmOptions {
                        components: k,
                        seed,
                        restarts: 1,
                        ..FgmmOptions::default().em
                    },
                    ..Default::default()
                };
                let (f, trace) = Fgmm::fit_traced(&pts, &opts).unwrap();
                total_rejected += f.rejected_steps;
                for w in trace.windows(2) {
                    assert!(w[1] >= w[0], "seed {seed} k {k}: {} -> {}", w[0], w[1]);
                }
                // The trace is the likelihood of real components: it starts at the GMM's,
                // fitted independently with the start's options, and ends at the kept
                // components' likelihood recomputed from scratch.
                let gmm = Gmm::fit(
                    &pts,
                    &EmOptions {
                        components: k,
                        seed,
                        restarts: opts.gmm_restarts,
                        tol: opts.gmm_tol,
                        ..EmOptions::default()
                    },
                )
                .unwrap();
                let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
                assert!(
                    rel(trace[0], gmm.log_likelihood) < 1e-9,
                    "seed {seed} k {k}"
                );
                assert!(
                    rel(*trace.last().unwrap(), f.log_likelihood(&pts)) < 1e-9,
                    "seed {seed} k {k}"
                );
            }
        }
        // Reported, not asserted: how often the fuzzy M-step overshot.
        println!("rejected fuzzy M-steps over 30 runs: {total_rejected}");
    }

    #[test]
    fn regression_recovers_nonlinear_curve() {
        let mut r = SplitMix64::new(21);
        let pts: Vec<Point> = (0..1500)
            .map(|_| {
                let s = r.next_f64();
                [s, (3.0 * s).sin() + 0.01 * r.normal()]
            })
            .collect();
        let f = Fgmm::fit(
            &pts,
            &FgmmOptions {
                em: EmOptions {
                    components: 3,
                    ..FgmmOptions::default().em
                },
                ..Default::default()
            },
        )
        .unwrap();
        for k in 1..20 {
            let s = k as f64 / 20.0;
            assert!(
                (f.regress(s) - (3.0 * s).sin()).abs() < 0.03,
                "s {s}: {}",
                f.regress(s)
            );
        }
    }

    #[test]
    fn conditional_mean_of_straight_components_is_gmr() {
        let mut r = SplitMix64::new(31);
        let pts: Vec<Point> = (0..800)
            .map(|_| {
                let s = r.next_f64();
                [s, (4.0 * s).sin() + 0.1 * r.normal()]
            })
            .collect();
        let g = Gmm::fit(
            &pts,
            &EmOptions {
                components: 3,
                ..Default::default()
            },
        )
        .unwrap();
        let st = Standardizer {
            mean: [0.0, 0.0],
            scale: [1.0, 1.0],
        };
        let components = g
            .components
            .iter()
            .map(|c| {
                let ([l1, l2], q) = eigen_sym2(&c.cov);
                Sgm {
                    weight: c.weight,
                    t: c.mean,
                    q,
                    a: 0.0,
                    b: 0.0,
                    var_arc: l1,
                    var_normal: l2,
                }
            })
            .collect();
        let f = unfitted(components, st);
        assert!((f.log_likelihood(&pts) - g.log_likelihood).abs() < 1e-6 * g.log_likelihood.abs());
        for k in 0..=20 {
            let s = k as f64 / 20.0;
            let (a, b) = (f.regress_conditional_mean(s), g.regress(s));
            assert!((a - b).abs() < 5e-4, "s {s}: conditional {a} gmr {b}");
        }
    }

    #[test]
    fn degenerate_inputs() {
        let same = vec![[0.5, 0.1]; 40];
        let opts = |k| FgmmOptions {
            em: EmOptions {
                components: k,
                ..FgmmOptions::default().em
            },
            ..Default::default()
        };
        assert!(
            Fgmm::fit(&same, &opts(2))
                .unwrap_err()
                .to_string()
                .contains("distinct")
        );
        let f = Fgmm::fit(&same, &opts(1)).unwrap();
        assert!((f.regress(0.5) - 0.1).abs() < 1e-9 && f.log_likelihood.is_finite());
        // A straight line of points: flat fallback, exact regression.
        let line: Vec<Point> = (0..100)
            .map(|i| [i as f64 / 99.0, 0.3 * i as f64 / 99.0])
            .collect();
        let f = Fgmm::fit(&line, &opts(1)).unwrap();
        assert!((f.regress(0.4) - 0.12).abs() < 1e-6, "{}", f.regress(0.4));
        assert!(
            Fgmm::fit(
                &line,
                &FgmmOptions {
                    fuzziness: 1.0,
                    ..opts(1)
                }
            )
            .is_err()
        );
    }
}
