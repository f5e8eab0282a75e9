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
        // Every restart runs to a loose tolerance, which already tells the basins apart; only
        // the best is then polished to `opts.tol` (EM converges linearly: the last digits cost
        // most of the iterations).
        let scout = EmOptions {
            tol: opts.tol.max(SCOUT_TOL),
            ..*opts
        };
        let mut best: Option<EmRun> = None;
        // k-means often ends in the same partition from different seeds; EM from a partition
        // already run would repeat that run exactly. Runs from different partitions mostly end
        // in the same optimum too: a run that comes within `SAME_OPTIMUM` of one already found
        // stops there (EM would only walk it the rest of the way).
        let mut seen: Vec<Vec<usize>> = Vec::with_capacity(opts.restarts);
        let mut optima: Vec<Vec<GmmComponent>> = Vec::with_capacity(opts.restarts);
        for _ in 0..opts.restarts {
            let assign = kmeans_pp(&z, opts.components, &mut rng);
            if seen.contains(&assign) {
                continue;
            }
            seen.push(assign.clone());
            let start = EmRun::from_assignment(&assign, opts.components);
            let Some(run) = em_run_until_known(&z, start, &scout, &optima) else {
                continue;
            };
            optima.push(run.comps.clone());
            if best
                .as_ref()
                .is_none_or(|b| run.trace.last() > b.trace.last())
            {
                best = Some(run);
            }
        }
        let best = best.ok_or_else(|| MotionError::Degenerate("no EM run".into()))?;
        let EmRun { comps, trace, .. } = if scout.tol > opts.tol {
            let iterations = best.trace.len();
            em_run(
                &z,
                best,
                &EmOptions {
                    max_iter: opts.max_iter.saturating_sub(iterations).max(1),
                    ..*opts
                },
            )
        } else {
            best
        };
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

    /// Conditional log-likelihood Σ_t log p(f_t | s_t) in closed form: the joint density over
    /// the mixture of the marginal Gaussians in s.
    pub fn conditional_log_likelihood(&self, points: &[Point]) -> f64 {
        let k = self.components.len().min(64);
        let (mut joint, mut marginal) = ([0.0; 64], [0.0; 64]);
        points
            .iter()
            .map(|p| {
                let o = Vector2::new(p[0], p[1]);
                for (i, c) in self.components.iter().take(k).enumerate() {
                    joint[i] = c.log_weighted_density(&o);
                    let v = c.cov[(0, 0)];
                    marginal[i] = c.weight.ln()
                        - 0.5 * (p[0] - c.mean[0]).powi(2) / v
                        - 0.5 * (std::f64::consts::TAU * v).ln();
                }
                log_sum_exp(&joint[..k]) - log_sum_exp(&marginal[..k])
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

/// Per-point tolerance of the restarts before the best is polished (see [`Gmm::fit_traced`]).
const SCOUT_TOL: f64 = 1e-4;

/// The state of an EM run: responsibilities of the last E-step, components, log-likelihood
/// trace (one entry per E-step).
struct EmRun {
    resp: Vec<f64>,
    comps: Vec<GmmComponent>,
    trace: Vec<f64>,
}

impl EmRun {
    /// A run about to start from a hard assignment.
    fn from_assignment(assign: &[usize], k: usize) -> Self {
        let mut resp = vec![0.0; assign.len() * k];
        for (t, a) in assign.iter().enumerate() {
            resp[t * k + a] = 1.0;
        }
        let comps = vec![
            GmmComponent {
                weight: 1.0 / k as f64,
                mean: Vector2::zeros(),
                cov: Matrix2::identity()
            };
            k
        ];
        Self {
            resp,
            comps,
            trace: Vec::new(),
        }
    }
}

/// M-step (eigenvalue-clamped covariance = the constrained maximizer) from responsibilities.
fn m_step(z: &[Vector2<f64>], resp: &[f64], floor: f64, comps: &mut [GmmComponent]) {
    let (n, k) = (z.len(), comps.len());
    for (i, c) in comps.iter_mut().enumerate() {
        let (mean, cov, sw) = weighted_moments_strided(z, resp, k, i);
        if sw <= 1e-12 {
            c.weight = 1e-300;
            continue;
        }
        *c = GmmComponent {
            weight: sw / n as f64,
            mean,
            cov: floor_cov(&cov, floor),
        };
    }
}

/// E-step in the log domain: fills `resp`, returns the log-likelihood.
fn e_step(z: &[Vector2<f64>], comps: &[GmmComponent], resp: &mut [f64]) -> f64 {
    let prepared: Vec<Prepared> = comps.iter().map(Prepared::new).collect();
    match prepared[..] {
        [a, b] => e_step_two(z, a, b, resp),
        _ => e_step_general(z, &prepared, resp),
    }
}

/// [`e_step`] for any number of components.
fn e_step_general(z: &[Vector2<f64>], prepared: &[Prepared], resp: &mut [f64]) -> f64 {
    let mut ll = LogSum::default();
    for (p, r) in z.iter().zip(resp.chunks_exact_mut(prepared.len())) {
        for (l, c) in r.iter_mut().zip(prepared) {
            *l = c.eval(p);
        }
        // The log-sum-exp's exponentials become the responsibilities.
        ll.add(softmax_in_place(r));
    }
    ll.total()
}

/// [`e_step`] for two components (the paper's case) without the general loops' overhead (a
/// quarter of the GMM's time): the larger log-density m, the smaller one's e = exp(l − m),
/// responsibilities 1/(1+e) and e/(1+e), log-likelihood m + ln(1 + e), as
/// [`softmax_in_place`] gives them.
fn e_step_two(z: &[Vector2<f64>], a: Prepared, b: Prepared, resp: &mut [f64]) -> f64 {
    let mut ll = LogSum::default();
    for (p, r) in z.iter().zip(resp.chunks_exact_mut(2)) {
        let (la, lb) = (a.eval(p), b.eval(p));
        let (m, d) = if la >= lb {
            (la, lb - la)
        } else {
            (lb, la - lb)
        };
        if !m.is_finite() {
            // Both densities vanish (or are not numbers): uniform, as the general path.
            (r[0], r[1]) = (0.5, 0.5);
            ll.add((m, 1.0));
            continue;
        }
        // Below e^-700 the term is lost in 1 + e anyway; `exp` takes a slow path there.
        let e = if d < -700.0 { 0.0 } else { d.exp() };
        let inv = 1.0 / (1.0 + e);
        (r[0], r[1]) = if la >= lb {
            (inv, e * inv)
        } else {
            (e * inv, inv)
        };
        ll.add((m, 1.0 + e));
    }
    ll.total()
}

/// A component's parameters as a flat vector for extrapolation: α, μ, the covariance's upper
/// triangle.
fn flat(c: &GmmComponent) -> [f64; 6] {
    [
        c.weight,
        c.mean[0],
        c.mean[1],
        c.cov[(0, 0)],
        c.cov[(0, 1)],
        c.cov[(1, 1)],
    ]
}

/// SQUAREM's extrapolated point (Varadhan & Roland 2008, scheme S3) from three successive EM
/// iterates, projected back onto valid parameters (weights positive and summing to 1,
/// covariances floored); None where the projection fails.
fn squarem_point(
    t0: &[GmmComponent],
    t1: &[GmmComponent],
    t2: &[GmmComponent],
    floor: f64,
) -> Option<Vec<GmmComponent>> {
    let (mut rr, mut vv) = (0.0, 0.0);
    for ((a, b), c) in t0.iter().zip(t1).zip(t2) {
        let (a, b, c) = (flat(a), flat(b), flat(c));
        for j in 0..6 {
            let r = b[j] - a[j];
            let v = c[j] - 2.0 * b[j] + a[j];
            rr += r * r;
            vv += v * v;
        }
    }
    if vv.is_nan() || vv <= 0.0 {
        return None;
    }
    let alpha = (-(rr / vv).sqrt()).min(-1.0);
    let mut out = Vec::with_capacity(t0.len());
    for ((a, b), c) in t0.iter().zip(t1).zip(t2) {
        let (a, b, c) = (flat(a), flat(b), flat(c));
        let x: [f64; 6] = std::array::from_fn(|j| {
            let r = b[j] - a[j];
            let v = c[j] - 2.0 * b[j] + a[j];
            a[j] - 2.0 * alpha * r + alpha * alpha * v
        });
        let cov = Matrix2::new(x[3], x[4], x[4], x[5]);
        if !(x[0] > 0.0 && x[3] > 0.0 && cov.determinant() > 0.0 && x.iter().all(|v| v.is_finite()))
        {
            return None;
        }
        out.push(GmmComponent {
            weight: x[0],
            mean: Vector2::new(x[1], x[2]),
            cov: floor_cov(&cov, floor),
        });
    }
    let total: f64 = out.iter().map(|c| c.weight).sum();
    out.iter_mut().for_each(|c| c.weight /= total);
    Some(out)
}

/// Largest difference (standardized units; covariances relative to their size) at which two
/// sets of components are taken for the same optimum.
const SAME_OPTIMUM: f64 = 1e-3;

/// Whether `a` and `b` are the same mixture up to the order of their components, within
/// [`SAME_OPTIMUM`].
fn same_optimum(a: &[GmmComponent], b: &[GmmComponent]) -> bool {
    let sorted = |c: &[GmmComponent]| {
        let mut c = c.to_vec();
        c.sort_by(|x, y| {
            x.mean[0]
                .total_cmp(&y.mean[0])
                .then(x.mean[1].total_cmp(&y.mean[1]))
        });
        c
    };
    let (a, b) = (sorted(a), sorted(b));
    a.len() == b.len()
        && a.iter().zip(&b).all(|(x, y)| {
            let scale = x.cov.norm().max(y.cov.norm());
            (x.weight - y.weight).abs() < SAME_OPTIMUM
                && (x.mean - y.mean).amax() < SAME_OPTIMUM
                && (x.cov - y.cov).amax() <= SAME_OPTIMUM * scale
        })
}

/// [`em_run`], abandoned (None) once its components come within [`SAME_OPTIMUM`] of one of
/// `known`, checked every `KNOWN_CHECK_EVERY` E-steps.
fn em_run_until_known(
    z: &[Vector2<f64>],
    run: EmRun,
    opts: &EmOptions,
    known: &[Vec<GmmComponent>],
) -> Option<EmRun> {
    if known.is_empty() {
        return Some(em_run(z, run, opts));
    }
    let mut run = run;
    let mut evals = 0;
    while evals < opts.max_iter {
        let before = run.trace.len();
        let chunk = EmOptions {
            max_iter: KNOWN_CHECK_EVERY.min(opts.max_iter - evals),
            ..*opts
        };
        run = em_run(z, run, &chunk);
        let steps = run.trace.len() - before;
        evals += steps.max(1);
        if known.iter().any(|k| same_optimum(k, &run.comps)) {
            return None;
        }
        // em_run stopped before its budget: converged.
        if steps < chunk.max_iter {
            break;
        }
    }
    Some(run)
}

/// E-steps between two comparisons of a restart with the optima already found.
const KNOWN_CHECK_EVERY: usize = 4;

/// Continues an EM run in standardized space for up to `opts.max_iter` E-steps, until an EM
/// iteration gains less than `opts.tol` per point. Accelerated by SQUAREM: two EM steps give
/// the direction of an extrapolation, kept only if its likelihood is at least the second
/// iterate's (so the trace stays monotone); EM alone converges linearly, in over a hundred
/// iterations on strongly overlapping components.
fn em_run(z: &[Vector2<f64>], run: EmRun, opts: &EmOptions) -> EmRun {
    let tol = opts.tol * z.len() as f64;
    let floor = opts.var_floor;
    let EmRun {
        mut resp,
        mut comps,
        mut trace,
    } = run;
    m_step(z, &resp, floor, &mut comps);
    let mut evals = 0;
    loop {
        let ll0 = e_step(z, &comps, &mut resp);
        evals += 1;
        let converged = trace.last().is_some_and(|prev: &f64| ll0 - prev < tol);
        trace.push(ll0);
        if converged || evals >= opts.max_iter {
            break;
        }
        let mut t1 = comps.clone();
        m_step(z, &resp, floor, &mut t1);
        let ll1 = e_step(z, &t1, &mut resp);
        evals += 1;
        if ll1 - ll0 < tol || evals >= opts.max_iter {
            trace.push(ll1);
            comps = t1;
            break;
        }
        let mut t2 = t1.clone();
        m_step(z, &resp, floor, &mut t2);
        trace.push(ll1);
        if let Some(tp) = squarem_point(&comps, &t1, &t2, floor) {
            let mut resp_p = resp.clone();
            let llp = e_step(z, &tp, &mut resp_p);
            evals += 1;
            if llp >= ll1 {
                trace.push(llp);
                // The next cycle starts from the EM step after the extrapolated point.
                comps = tp;
                m_step(z, &resp_p, floor, &mut comps);
                resp = resp_p;
                continue;
            }
        }
        comps = t2;
    }
    EmRun { resp, comps, trace }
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
    fn two_component_e_step_is_the_general_one() {
        let mut r = SplitMix64::new(8);
        let z: Vec<Vector2<f64>> = (0..500)
            .map(|_| Vector2::new(r.uniform(-4.0, 4.0), r.uniform(-40.0, 40.0)))
            .collect();
        let comps = [
            GmmComponent {
                weight: 0.3,
                mean: Vector2::new(-1.0, 0.5),
                cov: Matrix2::new(0.2, 0.05, 0.05, 0.1),
            },
            GmmComponent {
                weight: 0.7,
                mean: Vector2::new(1.5, -0.2),
                cov: Matrix2::new(0.01, 0.0, 0.0, 0.3),
            },
        ];
        let prepared: Vec<Prepared> = comps.iter().map(Prepared::new).collect();
        let (mut r2, mut rg) = (vec![0.0; 1000], vec![0.0; 1000]);
        let l2 = e_step_two(&z, prepared[0], prepared[1], &mut r2);
        let lg = e_step_general(&z, &prepared, &mut rg);
        assert!((l2 - lg).abs() <= 1e-12 * lg.abs(), "{l2} vs {lg}");
        for (a, b) in r2.iter().zip(&rg) {
            assert!((a - b).abs() <= 1e-15, "{a} vs {b}");
        }
        // Far points underflow one component entirely (the e^-700 cut) and both agree there.
        assert!(r2.contains(&0.0));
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
