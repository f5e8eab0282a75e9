//! Gaussian mixture model (eq. 7–9) fitted by EM in the log domain, and Gaussian mixture
//! regression (eq. 10–12).

use nalgebra::{Matrix2, Vector2};

use crate::error::MotionError;
use crate::mixture::{
    EmOptions, LogSum, Point, Standardizer, check_data, floor_cov, kmeans_pp, log_sum_exp,
    softmax_in_place, weighted_moments_strided,
};
use lfd_prng::SplitMix64;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// One Gaussian of the mixture (in the data space).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmmComponent {
    /// Mixing weight α_i.
    pub weight: f64,
    /// Mean μ_i = (μ_1i, μ_2i) (eq. 9).
    pub mean: Vector2<f64>,
    /// Covariance σ_i (eq. 9).
    pub cov: Matrix2<f64>,
}

impl GmmComponent {
    /// log(α_i p(o|θ_i)) with eq. 8.
    pub fn log_weighted_density(&self, o: &Vector2<f64>) -> f64 {
        Prepared::new(self).eval(o)
    }
}

/// A component with its inverse covariance and log normalization precomputed for the E-step.
#[derive(Debug, Clone, Copy)]
struct Prepared {
    mean: Vector2<f64>,
    /// Upper triangle of σ⁻¹: (xx, xy, yy).
    inv: [f64; 3],
    /// log α − log 2π − ½ log|σ|.
    log_norm: f64,
}

impl Prepared {
    fn new(c: &GmmComponent) -> Self {
        let det = c.cov.determinant();
        let inv = [
            c.cov[(1, 1)] / det,
            -c.cov[(0, 1)] / det,
            c.cov[(0, 0)] / det,
        ];
        Self {
            mean: c.mean,
            inv,
            log_norm: c.weight.ln() - LN_2PI - 0.5 * det.ln(),
        }
    }

    fn eval(&self, o: &Vector2<f64>) -> f64 {
        let (dx, dy) = (o[0] - self.mean[0], o[1] - self.mean[1]);
        self.log_norm
            - 0.5 * (self.inv[0] * dx * dx + 2.0 * self.inv[1] * dx * dy + self.inv[2] * dy * dy)
    }
}

/// A fitted GMM with its data-space log-likelihood (eq. 7, logarithm).
#[derive(Debug, Clone, PartialEq)]
pub struct Gmm {
    /// Components.
    pub components: Vec<GmmComponent>,
    /// log p(O_b | Θ) of the training data.
    pub log_likelihood: f64,
    /// EM iterations of the kept run.
    pub iterations: usize,
}

impl Gmm {
    /// Fits by EM from `restarts` k-means++ initializations, keeping the best log-likelihood.
    pub fn fit(points: &[Point], opts: &EmOptions) -> Result<Gmm, MotionError> {
        Ok(Self::fit_traced(points, opts)?.0)
    }

    /// As [`Gmm::fit`], also returning the log-likelihood after every iteration of the kept run.
    pub fn fit_traced(points: &[Point], opts: &EmOptions) -> Result<(Gmm, Vec<f64>), MotionError> {
        opts.validate()?;
        check_data(points, opts.components)?;
        let st = Standardizer::fit(points);
        let z: Vec<Vector2<f64>> = points.iter().map(|p| st.forward(p)).collect();
        let mut rng = SplitMix64::new(opts.seed);
        let mut best: Option<(Vec<GmmComponent>, Vec<f64>)> = None;
        for _ in 0..opts.restarts {
            let assign = kmeans_pp(&z, opts.components, &mut rng);
            let (comps, trace) = em_run(&z, &assign, opts);
            let better = match &best {
                None => true,
                Some((_, t)) => trace.last() > t.last(),
            };
            if better {
                best = Some((comps, trace));
            }
        }
        let (comps, trace) = best.ok_or_else(|| MotionError::Degenerate("no EM run".into()))?;
        // Back to the data space: o = mean + diag(scale)·z.
        let sc = Matrix2::new(st.scale[0], 0.0, 0.0, st.scale[1]);
        let m = Vector2::new(st.mean[0], st.mean[1]);
        let components = comps
            .iter()
            .map(|c| GmmComponent {
                weight: c.weight,
                mean: m + sc * c.mean,
                cov: sc * c.cov * sc,
            })
            .collect();
        let jac = st.log_jacobian() * points.len() as f64;
        let trace: Vec<f64> = trace.iter().map(|l| l + jac).collect();
        let log_likelihood = *trace.last().unwrap_or(&f64::NEG_INFINITY);
        Ok((
            Gmm {
                components,
                log_likelihood,
                iterations: trace.len(),
            },
            trace,
        ))
    }

    /// Data-space log-likelihood of `points`.
    pub fn log_likelihood(&self, points: &[Point]) -> f64 {
        let mut lp = vec![0.0; self.components.len()];
        points
            .iter()
            .map(|p| {
                let o = Vector2::new(p[0], p[1]);
                for (l, c) in lp.iter_mut().zip(&self.components) {
                    *l = c.log_weighted_density(&o);
                }
                log_sum_exp(&lp)
            })
            .sum()
    }

    /// GMR (eq. 10–12): f̄*(s) = Σ β_i(s) η_i(s), β from the marginal Gaussians in s.
    pub fn regress(&self, s: f64) -> f64 {
        let mut lb = [0.0; 64];
        let k = self.components.len().min(64);
        for (l, c) in lb.iter_mut().zip(&self.components) {
            let v = c.cov[(0, 0)];
            *l = c.weight.ln()
                - 0.5 * (s - c.mean[0]).powi(2) / v
                - 0.5 * (std::f64::consts::TAU * v).ln();
        }
        let norm = log_sum_exp(&lb[..k]);
        self.components
            .iter()
            .zip(&lb[..k])
            .map(|(c, l)| {
                let eta = c.mean[1] + c.cov[(0, 1)] / c.cov[(0, 0)] * (s - c.mean[0]);
                (l - norm).exp() * eta
            })
            .sum()
    }

    /// The component axes as lines f = a_ri s + b_ri of eq. 18.
    pub fn axes(&self) -> Vec<(f64, f64)> {
        self.components
            .iter()
            .map(|c| {
                let a = c.cov[(0, 1)] / c.cov[(0, 0)];
                (a, c.mean[1] - a * c.mean[0])
            })
            .collect()
    }
}

/// One EM run in standardized space from a hard assignment; returns components and the
/// log-likelihood trace (one entry per E-step).
fn em_run(z: &[Vector2<f64>], assign: &[usize], opts: &EmOptions) -> (Vec<GmmComponent>, Vec<f64>) {
    let (n, k) = (z.len(), opts.components);
    let mut resp = vec![0.0; n * k];
    for (t, a) in assign.iter().enumerate() {
        resp[t * k + a] = 1.0;
    }
    let mut comps = vec![
        GmmComponent {
            weight: 1.0 / k as f64,
            mean: Vector2::zeros(),
            cov: Matrix2::identity()
        };
        k
    ];
    let mut trace = Vec::new();
    for _ in 0..opts.max_iter {
        // M-step (eigenvalue-clamped covariance = constrained maximizer).
        for (i, c) in comps.iter_mut().enumerate() {
            let (mean, cov, sw) = weighted_moments_strided(z, &resp, k, i);
            if sw <= 1e-12 {
                c.weight = 1e-300;
                continue;
            }
            *c = GmmComponent {
                weight: sw / n as f64,
                mean,
                cov: floor_cov(&cov, opts.var_floor),
            };
        }
        // E-step in the log domain.
        let prepared: Vec<Prepared> = comps.iter().map(Prepared::new).collect();
        let mut ll = LogSum::default();
        for (t, p) in z.iter().enumerate() {
            let r = &mut resp[t * k..(t + 1) * k];
            for (l, c) in r.iter_mut().zip(&prepared) {
                *l = c.eval(p);
            }
            // The log-sum-exp's exponentials become the responsibilities.
            ll.add(softmax_in_place(r));
        }
        let ll = ll.total();
        let done = trace
            .last()
            .is_some_and(|prev: &f64| ll - prev < opts.tol * n as f64);
        trace.push(ll);
        if done {
            break;
        }
    }
    (comps, trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(seed: u64) -> Vec<Point> {
        // Two known Gaussians: weights 0.3/0.7.
        let mut r = SplitMix64::new(seed);
        let mut pts = Vec::new();
        for t in 0..3000 {
            let (u, v) = (r.normal(), r.normal());
            if t % 10 < 3 {
                pts.push([0.2 + 0.05 * u, 1.0 + 0.3 * (0.6 * u + 0.8 * v)]);
            } else {
                pts.push([0.7 + 0.1 * u, -0.5 + 0.1 * v]);
            }
        }
        pts
    }

    #[test]
    fn recovers_known_mixture() {
        let g = Gmm::fit(
            &sample(5),
            &EmOptions {
                components: 2,
                ..Default::default()
            },
        )
        .unwrap();
        let mut c = g.components.clone();
        c.sort_by(|a, b| a.mean[0].total_cmp(&b.mean[0]));
        assert!((c[0].weight - 0.3).abs() < 0.02 && (c[1].weight - 0.7).abs() < 0.02);
        assert!((c[0].mean - Vector2::new(0.2, 1.0)).norm() < 0.02);
        assert!((c[1].mean - Vector2::new(0.7, -0.5)).norm() < 0.02);
        // True covariance of component 0: var s 0.0025, cov 0.05·0.3·0.6 = 0.009, var f 0.09.
        assert!((c[0].cov[(0, 0)] - 0.0025).abs() < 3e-4);
        assert!((c[0].cov[(0, 1)] - 0.009).abs() < 2e-3);
        assert!((c[0].cov[(1, 1)] - 0.09).abs() < 1e-2);
        assert!((c[1].cov[(0, 0)] - 0.01).abs() < 1e-3 && c[1].cov[(0, 1)].abs() < 1e-3);
        assert!(
            (g.log_likelihood - g.log_likelihood(&sample(5))).abs() < 1e-6 * g.log_likelihood.abs()
        );
    }

    #[test]
    fn em_log_likelihood_never_decreases() {
        for seed in 0..10 {
            let mut r = SplitMix64::new(seed + 100);
            let pts: Vec<Point> = (0..400)
                .map(|_| {
                    let s = r.next_f64();
                    [s, (6.0 * s).sin() + 0.1 * r.normal()]
                })
                .collect();
            for k in 1..=4 {
                let (_, trace) = Gmm::fit_traced(
                    &pts,
                    &EmOptions {
                        components: k,
                        seed,
                        restarts: 1,
                        ..Default::default()
                    },
                )
                .unwrap();
                for w in trace.windows(2) {
                    assert!(
                        w[1] >= w[0] - 1e-9 * w[0].abs(),
                        "seed {seed} k {k}: {} -> {}",
                        w[0],
                        w[1]
                    );
                }
            }
        }
    }

    #[test]
    fn gmr_recovers_nonlinear_curve() {
        let mut r = SplitMix64::new(9);
        let pts: Vec<Point> = (0..2000)
            .map(|_| {
                let s = r.next_f64();
                [s, (3.0 * s).sin() + 0.01 * r.normal()]
            })
            .collect();
        let g = Gmm::fit(
            &pts,
            &EmOptions {
                components: 8,
                ..Default::default()
            },
        )
        .unwrap();
        for k in 1..20 {
            let s = k as f64 / 20.0;
            assert!(
                (g.regress(s) - (3.0 * s).sin()).abs() < 0.03,
                "s {s}: {}",
                g.regress(s)
            );
        }
    }

    #[test]
    fn degenerate_inputs() {
        let same = vec![[0.5, 0.1]; 50];
        let e = Gmm::fit(
            &same,
            &EmOptions {
                components: 2,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("only 1 distinct"), "{e}");
        // One component on identical points: sound (floored covariance), regression returns the value.
        let g = Gmm::fit(
            &same,
            &EmOptions {
                components: 1,
                ..Default::default()
            },
        )
        .unwrap();
        assert!((g.regress(0.5) - 0.1).abs() < 1e-12 && g.log_likelihood.is_finite());
        let e = Gmm::fit(
            &[[f64::NAN, 0.0]],
            &EmOptions {
                components: 1,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("non-finite"));
        assert!(
            Gmm::fit(
                &same,
                &EmOptions {
                    components: 0,
                    ..Default::default()
                }
            )
            .is_err()
        );
    }
}
