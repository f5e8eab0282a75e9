//! Dynamic movement primitives (eq. 1–6): one point attractor per Cartesian axis driven by a
//! phase-dependent nonlinear force, its learning from a demonstration by least squares, and a
//! multi-axis wrapper for online stepping at 1 kHz.

use nalgebra::{DMatrix, DVector, SVector};

use crate::error::MotionError;

/// Largest supported number of basis functions `n_basis`.
pub const MAX_BASIS: usize = 64;

/// DMP constants of eq. 1–4.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DmpParams {
    /// Spring constant d1 of eq. 1 (1/s² after division by τ_s²).
    pub d1: f64,
    /// Damping constant d2 of eq. 1.
    pub d2: f64,
    /// Decay rate α_s of the canonical system (eq. 2).
    pub alpha_s: f64,
    /// Temporal scaling factor τ_s in seconds (eq. 1–2).
    pub tau_s: f64,
    /// Number n_s of normalized Gaussians in the nonlinear term (eq. 3–4).
    pub n_basis: usize,
    /// Where the centres b_i of eq. 4 lie in [0, 1].
    pub centres: CentreSpacing,
    /// The factor λ ∈ [0, 1] of eq. 1's −d1 (x_g − x_0) s term: 1 is the paper's eq. 1, 0
    /// the form without it ([`Formulation`]); absent in model files before format version 5,
    /// which knew only the paper's.
    #[serde(default = "paper_start_goal_term")]
    pub start_goal_term: f64,
}

fn paper_start_goal_term() -> f64 {
    Formulation::Paper.start_goal_term()
}

/// The two published transformation systems that [`DmpParams::start_goal_term`] spans.
///
/// Both share eq. 2–4; they differ in how a model learned between one start and goal moves to
/// another. With the paper's term the attractor slides from x_0 to x_g as the phase decays, so
/// the learned deviation f stays relative to the start-to-goal interpolation; without it, f
/// stays relative to the goal and the spring alone pulls the start's offset away. Which
/// generalizes better depends on how the demonstrations vary (BENCHMARKS.md, "Generalization");
/// since the reproduction is linear in λ, the default learning fits λ between them
/// ([`crate::learning::Tuning`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Formulation {
    /// The paper's eq. 1 (as Pastor et al. 2009, ICRA, "Learning and generalization of motor
    /// skills by learning from demonstration"): τ_s v̇ = d1 (x_g − x) − d2 v − d1 (x_g − x_0) s
    /// + d1 f(s); λ = 1.
    Paper,
    /// Eq. 1 without the start-goal term: τ_s v̇ = d1 (x_g − x) − d2 v + d1 f(s), the
    /// transformation system of Ijspeert et al. 2013 (Neural Computation 25(2), eq. 2.1)
    /// without its (g − y_0) scaling of f, which is how movement_primitives' `DMP` runs by
    /// default (`smooth_scaling=False`); λ = 0.
    GoalOnly,
}

impl Formulation {
    /// Both, the paper's first.
    pub const ALL: [Formulation; 2] = [Formulation::Paper, Formulation::GoalOnly];

    /// Name as accepted on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::GoalOnly => "goal-only",
        }
    }

    /// Its [`DmpParams::start_goal_term`].
    pub fn start_goal_term(self) -> f64 {
        match self {
            Formulation::Paper => 1.0,
            Formulation::GoalOnly => 0.0,
        }
    }
}

impl std::str::FromStr for Formulation {
    type Err = MotionError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Formulation::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                MotionError::Demos(format!(
                    "unknown formulation `{s}`: expected paper or goal-only"
                ))
            })
    }
}

/// Placement of the basis centres b_i of eq. 4. The paper says only "distributed evenly in the
/// interval [0, 1]"; both readings are offered.
///
/// With α_s = 25/3 the phase passes s = 0.1 at t = 0.28 τ_s, so centres evenly in s put eight of
/// ten functions in the first 28 % of the motion and leave the rest to one function whose
/// contribution is multiplied by s → 0: what a demonstration does after t ≈ 0.4 τ_s cannot be
/// represented at all. Centres evenly in normalized time t ∈ [0, 1] (b_i = exp(−α_s t_i), widths
/// from the local spacing; the usual DMP practice) cover the whole motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CentreSpacing {
    /// b_i = exp(−α_s · i/(n_s − 1)): evenly over the normalized duration.
    #[default]
    Time,
    /// b_i = i/(n_s − 1): evenly over the phase.
    Phase,
}

impl CentreSpacing {
    /// Name as written in model files and accepted on the command line.
    pub fn name(self) -> &'static str {
        match self {
            CentreSpacing::Time => "time",
            CentreSpacing::Phase => "phase",
        }
    }
}

impl Default for DmpParams {
    /// Critically damped gains (d2² = 4·d1): d1 = 156.25, d2 = 25, α_s = 25/3, τ_s = 1 s, n_s = 10
    /// centres evenly in normalized time.
    fn default() -> Self {
        Self {
            d1: 156.25,
            d2: 25.0,
            alpha_s: 25.0 / 3.0,
            tau_s: 1.0,
            n_basis: 10,
            centres: CentreSpacing::Time,
            start_goal_term: 1.0,
        }
    }
}

impl DmpParams {
    /// The gains exactly as printed in the paper (d1 = 25, d2 = (25/2)² = 156.25): these are
    /// swapped with respect to critical damping (damping ratio ≈ 15.6, heavily overdamped) and
    /// leave the motion drifting.
    pub fn paper_printed() -> Self {
        Self {
            d1: 25.0,
            d2: 156.25,
            ..Self::default()
        }
    }

    /// Checks every field, naming the first one out of range.
    pub fn validate(&self) -> Result<(), MotionError> {
        let pos = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(MotionError::InvalidParam {
                    field,
                    value,
                    allowed: "finite and > 0",
                })
            }
        };
        pos("d1", self.d1)?;
        pos("d2", self.d2)?;
        pos("alpha_s", self.alpha_s)?;
        pos("tau_s", self.tau_s)?;
        if !(0.0..=1.0).contains(&self.start_goal_term) {
            return Err(MotionError::InvalidParam {
                field: "start_goal_term",
                value: self.start_goal_term,
                allowed: "in [0, 1]",
            });
        }
        if !(2..=MAX_BASIS).contains(&self.n_basis) {
            return Err(MotionError::InvalidParam {
                field: "n_basis",
                value: self.n_basis as f64,
                allowed: "an integer in 2..=64",
            });
        }
        Ok(())
    }

    /// Phase s(t) = exp(−α_s t / τ_s), the solution of eq. 2 with s_0 = 1.
    pub fn phase(&self, t_s: f64) -> f64 {
        (-self.alpha_s * t_s / self.tau_s).exp()
    }
}

/// The normalized Gaussian basis of eq. 4 with centres b_i placed by [`CentreSpacing`] and
/// variances a_i = h_i²/2 from the spacing h_i to the next centre (the last one copies its
/// neighbour's).
///
/// With centres evenly in s and one width, neighbouring Gaussians differ by a factor that changes
/// geometrically, so that case is evaluated relative to the nearest centre with one `exp` per call
/// instead of n_s. Time-spaced centres take one `exp` per function, relative to the largest
/// exponent. Neither can underflow to 0/0.
#[derive(Debug, Clone)]
pub struct Basis {
    n: usize,
    spacing: CentreSpacing,
    /// h / a for the `Phase` layout's spacing h.
    h_over_a: f64,
    /// exp(−h²/(2a)).
    exp_neg_c: f64,
    /// exp(−h²/a), the ratio between successive neighbour factors.
    rho: f64,
    /// Centres b_i (both layouts).
    centres: [f64; MAX_BASIS],
    /// 1/(2 a_i) (both layouts).
    inv_two_var: [f64; MAX_BASIS],
}

impl Basis {
    /// Basis with `n` functions evenly in s (2 ≤ n ≤ [`MAX_BASIS`], checked by
    /// [`DmpParams::validate`]).
    pub fn new(n: usize) -> Self {
        Self::with_spacing(n, CentreSpacing::Phase, 1.0)
    }

    /// The basis `params` describe.
    pub fn for_params(params: &DmpParams) -> Self {
        Self::with_spacing(params.n_basis, params.centres, params.alpha_s)
    }

    /// Basis with `n` functions laid out by `spacing`; `alpha_s` maps normalized time to phase.
    pub fn with_spacing(n: usize, spacing: CentreSpacing, alpha_s: f64) -> Self {
        let n = n.clamp(2, MAX_BASIS);
        let h = 1.0 / (n - 1) as f64;
        let a = 0.5 * h * h;
        let c = h * h / (2.0 * a);
        let mut centres = [0.0; MAX_BASIS];
        let mut inv_two_var = [0.0; MAX_BASIS];
        for (i, b) in centres.iter_mut().take(n).enumerate() {
            *b = match spacing {
                CentreSpacing::Phase => i as f64 * h,
                CentreSpacing::Time => (-alpha_s * i as f64 * h).exp(),
            };
        }
        for i in 0..n {
            let hi = if i + 1 < n {
                (centres[i] - centres[i + 1]).abs()
            } else {
                (centres[i - 1] - centres[i]).abs()
            };
            inv_two_var[i] = 1.0 / (hi * hi).max(1e-300);
        }
        Self {
            n,
            spacing,
            h_over_a: h / a,
            exp_neg_c: (-c).exp(),
            rho: (-2.0 * c).exp(),
            centres,
            inv_two_var,
        }
    }

    /// Number of functions.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (at least two functions).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Index of the centre nearest to s (s ≥ 0 rounds half up; the cast floors and saturates, and
    /// avoids `f64::round`, a libm call on baseline x86-64). `Phase` layout only.
    fn nearest(&self, s: f64, n: usize) -> usize {
        ((s * (self.n - 1) as f64 + 0.5).max(0.0) as usize).min(n - 1)
    }

    /// Centre b_i of function `i`.
    pub fn centre(&self, i: usize) -> f64 {
        self.centres[i]
    }

    /// Variance a_i of function `i`.
    pub fn variance(&self, i: usize) -> f64 {
        0.5 / self.inv_two_var[i]
    }

    /// Writes ψ_i(s) of eq. 4 into `out[..n]` (unnormalized, relative to the largest) and
    /// returns their sum; ψ_i = out[i] / sum.
    pub(crate) fn raw(&self, s: f64, out: &mut [f64]) -> f64 {
        let n = self.n.min(out.len());
        if n == 0 {
            return 1.0;
        }
        if self.spacing == CentreSpacing::Time {
            let mut top = f64::NEG_INFINITY;
            for (i, o) in out.iter_mut().take(n).enumerate() {
                let d = s - self.centres[i];
                *o = -d * d * self.inv_two_var[i];
                top = top.max(*o);
            }
            let mut sum = 0.0;
            for o in out.iter_mut().take(n) {
                *o = (*o - top).exp();
                sum += *o;
            }
            return sum;
        }
        let k = self.nearest(s, n);
        let d = s - self.centre(k);
        let e = (d * self.h_over_a).exp();
        out[k] = 1.0;
        let mut sum = 1.0;
        // Upward: g_{k+j+1}/g_{k+j} = exp(d·h/a − c)·ρ^j.
        let mut q = e * self.exp_neg_c;
        let mut g = 1.0;
        for i in (k + 1)..n {
            g *= q;
            q *= self.rho;
            out[i] = g;
            sum += g;
        }
        // Downward: g_{k−j−1}/g_{k−j} = exp(−d·h/a − c)·ρ^j.
        let mut q = self.exp_neg_c / e;
        let mut g = 1.0;
        for i in (0..k).rev() {
            g *= q;
            q *= self.rho;
            out[i] = g;
            sum += g;
        }
        sum
    }

    /// Normalized basis values ψ_i(s) (eq. 4) written into `out` (length n).
    pub fn psi(&self, s: f64, out: &mut [f64]) {
        let mut buf = [0.0; MAX_BASIS];
        let sum = self.raw(s, &mut buf[..self.n]);
        for (o, g) in out.iter_mut().zip(buf.iter()).take(self.n) {
            *o = g / sum;
        }
    }

    /// f(s) = Σ ω_i ψ_i(s) s (eq. 3). `weights` must have length n. For the `Phase` layout fused
    /// with the basis recursion (no buffer): one `exp`, 2n multiply-adds and one division.
    pub fn forcing(&self, weights: &[f64], s: f64) -> f64 {
        let n = self.n.min(weights.len());
        if n == 0 {
            return 0.0;
        }
        if self.spacing == CentreSpacing::Time {
            let mut buf = [0.0; MAX_BASIS];
            let sum = self.raw(s, &mut buf[..n]);
            let acc: f64 = weights[..n].iter().zip(&buf[..n]).map(|(w, g)| w * g).sum();
            return acc / sum * s;
        }
        let k = self.nearest(s, n);
        let d = s - self.centre(k);
        let e = (d * self.h_over_a).exp();
        let (mut sum, mut acc) = (1.0, weights[k]);
        let (mut q, mut g) = (e * self.exp_neg_c, 1.0);
        for w in &weights[k + 1..n] {
            g *= q;
            q *= self.rho;
            sum += g;
            acc += w * g;
        }
        let (mut q, mut g) = (self.exp_neg_c / e, 1.0);
        for w in weights[..k].iter().rev() {
            g *= q;
            q *= self.rho;
            sum += g;
            acc += w * g;
        }
        acc / sum * s
    }
}

/// Exact zero-order-hold discretization of the linear part of eq. 1 for one (dt, τ_s) pair.
#[derive(Debug, Clone, Copy)]
struct StepCache {
    dt_s: f64,
    tau_s: f64,
    /// exp(A·dt) for the state (x, v), A = (1/τ)[[0, 1], [−d1, −d2]].
    phi: [[f64; 2]; 2],
    /// exp(−α_s dt / τ_s): exact phase update of eq. 2.
    decay: f64,
}

impl StepCache {
    fn new(p: &DmpParams, dt_s: f64, tau_s: f64) -> Self {
        let a = [[0.0, 1.0 / tau_s], [-p.d1 / tau_s, -p.d2 / tau_s]];
        // exp(A h) = e^{m h}[C·I + S·(A − m I)], m = tr/2, q² = m² − det (Cayley–Hamilton).
        let m = 0.5 * (a[0][0] + a[1][1]);
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let q2 = m * m - det;
        let h = dt_s;
        let (c, s) = if q2.abs() * h * h < 1e-12 {
            (1.0 + 0.5 * q2 * h * h, h * (1.0 + q2 * h * h / 6.0))
        } else if q2 > 0.0 {
            let q = q2.sqrt();
            ((q * h).cosh(), (q * h).sinh() / q)
        } else {
            let q = (-q2).sqrt();
            ((q * h).cos(), (q * h).sin() / q)
        };
        let e = (m * h).exp();
        let phi = [
            [e * (c + s * (a[0][0] - m)), e * s * a[0][1]],
            [e * s * a[1][0], e * (c + s * (a[1][1] - m))],
        ];
        Self {
            dt_s,
            tau_s,
            phi,
            decay: (-p.alpha_s * dt_s / tau_s).exp(),
        }
    }
}

/// Kinematic state of one axis after a step (physical units: m, m/s, m/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisState {
    /// Position x.
    pub position: f64,
    /// Velocity ẋ = v / τ_s.
    pub velocity: f64,
    /// Acceleration ẍ = v̇ / τ_s.
    pub acceleration: f64,
}

/// One DMP (eq. 1–4) for one Cartesian axis, stepped online.
///
/// The linear spring–damper part is integrated exactly over each step (matrix exponential),
/// the force term with the trapezoidal rule between the phase at the start and the end of the
/// step, and the phase exactly — so any dt is stable and 1 kHz stepping is second-order accurate.
/// Goal and τ_s may change between steps; position and physical velocity stay continuous.
#[derive(Debug, Clone)]
pub struct Dmp {
    params: DmpParams,
    basis: Basis,
    weights: [f64; MAX_BASIS],
    x0: f64,
    goal: f64,
    x: f64,
    /// Scaled velocity v = τ_s ẋ of eq. 1.
    v: f64,
    s: f64,
    /// f(s) at the current phase (reused as the start value of the next step).
    f_now: f64,
    /// Coupling acceleration (m/s²) added to ẍ over the last step ([`Dmp::step_coupled`]).
    coupling_m_s2: f64,
    cache: StepCache,
}

impl Dmp {
    /// A DMP with the given parameters and weights ω_s (length n_basis), at rest at 0 with goal 0.
    pub fn new(params: DmpParams, weights: &[f64]) -> Result<Self, MotionError> {
        params.validate()?;
        if weights.len() != params.n_basis {
            return Err(MotionError::InvalidParam {
                field: "weights.len",
                value: weights.len() as f64,
                allowed: "equal to n_basis",
            });
        }
        if let Some(w) = weights.iter().find(|w| !w.is_finite()) {
            return Err(MotionError::InvalidParam {
                field: "weights",
                value: *w,
                allowed: "finite",
            });
        }
        let mut buf = [0.0; MAX_BASIS];
        buf[..weights.len()].copy_from_slice(weights);
        let basis = Basis::for_params(&params);
        let f_now = basis.forcing(&buf[..params.n_basis], 1.0);
        Ok(Self {
            params,
            basis,
            weights: buf,
            x0: 0.0,
            goal: 0.0,
            x: 0.0,
            v: 0.0,
            s: 1.0,
            f_now,
            coupling_m_s2: 0.0,
            cache: StepCache::new(&params, 1e-3, params.tau_s),
        })
    }

    /// Parameters (τ_s reflects the latest [`Dmp::set_tau_s`]).
    pub fn params(&self) -> &DmpParams {
        &self.params
    }

    /// Weights ω_s.
    pub fn weights(&self) -> &[f64] {
        &self.weights[..self.params.n_basis]
    }

    /// Restarts the motion at rest at `x0` with goal `goal` and phase s = 1.
    pub fn reset(&mut self, x0: f64, goal: f64) -> Result<(), MotionError> {
        finite("x0", x0)?;
        finite("goal", goal)?;
        self.x0 = x0;
        self.goal = goal;
        self.x = x0;
        self.v = 0.0;
        self.s = 1.0;
        self.f_now = self.basis.forcing(self.weights(), 1.0);
        self.coupling_m_s2 = 0.0;
        Ok(())
    }

    /// Moves the attractor x_g (Fig. 10); the state stays continuous.
    pub fn set_goal(&mut self, goal: f64) -> Result<(), MotionError> {
        finite("goal", goal)?;
        self.goal = goal;
        Ok(())
    }

    /// Current goal x_g.
    pub fn goal(&self) -> f64 {
        self.goal
    }

    /// Start x_0 of the current motion.
    pub fn start(&self) -> f64 {
        self.x0
    }

    /// Changes the duration factor τ_s mid-motion. Position and the physical velocity ẋ are kept
    /// (v = τ_s ẋ is rescaled), so the motion stays continuous and only its pace changes.
    pub fn set_tau_s(&mut self, tau_s: f64) -> Result<(), MotionError> {
        positive("tau_s", tau_s)?;
        self.v *= tau_s / self.params.tau_s;
        self.params.tau_s = tau_s;
        Ok(())
    }

    /// Canonical phase s (eq. 2).
    pub fn phase(&self) -> f64 {
        self.s
    }

    /// Current state.
    pub fn state(&self) -> AxisState {
        let tau = self.params.tau_s;
        AxisState {
            position: self.x,
            velocity: self.v / tau,
            acceleration: self.accel(self.f_now),
        }
    }

    /// Acceleration ẍ from eq. 1 at the current state with force term `f`, plus the coupling
    /// term of the last step.
    fn accel(&self, f: f64) -> f64 {
        let p = &self.params;
        let span = p.start_goal_term * (self.goal - self.x0);
        let tv = p.d1 * (self.goal - self.x) - p.d2 * self.v - p.d1 * span * self.s + p.d1 * f;
        tv / (p.tau_s * p.tau_s) + self.coupling_m_s2
    }

    /// Advances the motion by `dt_s` seconds (allocation-free; any dt > 0).
    pub fn step(&mut self, dt_s: f64) -> Result<AxisState, MotionError> {
        self.step_coupled(dt_s, 0.0)
    }

    /// [`Dmp::step`] with a coupling term (e.g. obstacle repulsion): `coupling_m_s2` is added to
    /// the acceleration ẍ of eq. 1 (τ_s v̇ gains τ_s² · coupling) and held over the step, exactly
    /// integrated with the linear part.
    pub fn step_coupled(
        &mut self,
        dt_s: f64,
        coupling_m_s2: f64,
    ) -> Result<AxisState, MotionError> {
        finite("coupling_m_s2", coupling_m_s2)?;
        let s1 = self.prepare(dt_s)?;
        let f1 = self.basis.forcing(&self.weights[..self.params.n_basis], s1);
        self.advance(s1, f1, coupling_m_s2);
        Ok(self.state())
    }

    /// Coupling acceleration (m/s²) applied over the last step (0 after [`Dmp::step`] and
    /// [`Dmp::reset`]).
    pub fn coupling_m_s2(&self) -> f64 {
        self.coupling_m_s2
    }

    /// Overwrites position x and physical velocity ẋ (used by the obstacle projection of
    /// [`crate::obstacle`]); phase, goal and start are kept.
    pub(crate) fn set_state(&mut self, position: f64, velocity: f64) {
        self.x = position;
        self.v = velocity * self.params.tau_s;
    }

    /// Checks dt, refreshes the discretization for (dt, τ_s) and returns the phase at the end of
    /// the step.
    fn prepare(&mut self, dt_s: f64) -> Result<f64, MotionError> {
        positive("dt_s", dt_s)?;
        if self.cache.dt_s != dt_s || self.cache.tau_s != self.params.tau_s {
            self.cache = StepCache::new(&self.params, dt_s, self.params.tau_s);
        }
        Ok(self.s * self.cache.decay)
    }

    /// Advances the state over the prepared step to phase `s1`, where the force term is `f1`,
    /// with the coupling acceleration `c` held over the step.
    fn advance(&mut self, s1: f64, f1: f64, c: f64) {
        // Input u/d1 of τ v̇ = −d1 x − d2 v + u, averaged over the step (trapezoid): the
        // equilibrium x* = u/d1 about which the linear part is propagated exactly. The coupling
        // adds τ² c to u.
        let span = self.params.start_goal_term * (self.goal - self.x0);
        let tau = self.params.tau_s;
        let x_star = self.goal - span * 0.5 * (self.s + s1)
            + 0.5 * (self.f_now + f1)
            + tau * tau * c / self.params.d1;
        let e = self.x - x_star;
        let phi = &self.cache.phi;
        self.x = x_star + phi[0][0] * e + phi[0][1] * self.v;
        self.v = phi[1][0] * e + phi[1][1] * self.v;
        self.s = s1;
        self.f_now = f1;
        self.coupling_m_s2 = c;
    }

    /// Rolls out `n` steps of `dt_s` from the current state; element 0 is the current state.
    pub fn rollout(&mut self, dt_s: f64, n: usize) -> Result<Vec<AxisState>, MotionError> {
        let mut out = Vec::with_capacity(n + 1);
        out.push(self.state());
        for _ in 0..n {
            out.push(self.step(dt_s)?);
        }
        Ok(out)
    }
}

/// Errors unless `v` is finite and positive, naming `field`.
pub(crate) fn positive(field: &'static str, v: f64) -> Result<(), MotionError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(MotionError::InvalidParam {
            field,
            value: v,
            allowed: "finite and > 0",
        })
    }
}

fn finite(field: &'static str, v: f64) -> Result<(), MotionError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(MotionError::InvalidParam {
            field,
            value: v,
            allowed: "finite",
        })
    }
}

/// First derivative of uniformly sampled `y` by finite differences: central (second-order) in
/// the interior, second-order one-sided at the ends (as numpy.gradient with edge_order = 2).
pub fn gradient(y: &[f64], dt_s: f64) -> Vec<f64> {
    let n = y.len();
    let mut d = vec![0.0; n];
    if n < 2 {
        return d;
    }
    if n == 2 {
        let g = (y[1] - y[0]) / dt_s;
        return vec![g, g];
    }
    for i in 1..n - 1 {
        d[i] = (y[i + 1] - y[i - 1]) / (2.0 * dt_s);
    }
    d[0] = (-3.0 * y[0] + 4.0 * y[1] - y[2]) / (2.0 * dt_s);
    d[n - 1] = (3.0 * y[n - 1] - 4.0 * y[n - 2] + y[n - 3]) / (2.0 * dt_s);
    d
}

/// Target force samples of a demonstration by eq. 6.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcingTargets {
    /// Phase s_t = exp(−α_s t / τ_s) at each sample.
    pub s: Vec<f64>,
    /// f*(s_t) of eq. 6.
    pub f: Vec<f64>,
    /// Start x_0 (first sample).
    pub start: f64,
    /// Goal x_g (last sample).
    pub goal: f64,
}

/// f*(s) of eq. 6 for a trajectory `x` sampled every `dt_s` from t = 0, with x_0 its first and
/// x_g its last sample: f* = (τ_s² ẍ + d2 τ_s ẋ)/d1 − (x_g − x) + (x_g − x_0)s. (The paper's
/// printed τ_s ẍ + d2 ẋ is the same for τ_s = 1; the squared form follows from v = τ_s ẋ.)
/// The last term is scaled by [`DmpParams::start_goal_term`], as in eq. 1.
pub fn forcing_targets(
    params: &DmpParams,
    x: &[f64],
    dt_s: f64,
) -> Result<ForcingTargets, MotionError> {
    params.validate()?;
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(MotionError::InvalidParam {
            field: "dt_s",
            value: dt_s,
            allowed: "finite and > 0",
        });
    }
    if x.len() < 3 {
        return Err(MotionError::InvalidParam {
            field: "samples",
            value: x.len() as f64,
            allowed: ">= 3",
        });
    }
    let xd = gradient(x, dt_s);
    let xdd = gradient(&xd, dt_s);
    let (x0, xg) = (x[0], x[x.len() - 1]);
    let tau = params.tau_s;
    let mut s = Vec::with_capacity(x.len());
    let mut f = Vec::with_capacity(x.len());
    for i in 0..x.len() {
        let si = params.phase(i as f64 * dt_s);
        s.push(si);
        f.push(
            (tau * tau * xdd[i] + params.d2 * tau * xd[i]) / params.d1 - (xg - x[i])
                + params.start_goal_term * (xg - x0) * si,
        );
    }
    Ok(ForcingTargets {
        s,
        f,
        start: x0,
        goal: xg,
    })
}

/// Weights ω_s minimizing Σ_t (f_t − Σ_i ω_i ψ_i(s_t) s_t)² (eq. 3), by the normal equations with
/// a tiny ridge (1e-9 of the mean diagonal) that keeps basis functions without data at 0 weight.
pub fn fit_weights(params: &DmpParams, s: &[f64], f: &[f64]) -> Result<Vec<f64>, MotionError> {
    params.validate()?;
    if s.len() != f.len() || s.is_empty() {
        return Err(MotionError::InvalidParam {
            field: "targets",
            value: s.len() as f64,
            allowed: "non-empty, s and f of equal length",
        });
    }
    if let Some(v) = s.iter().chain(f.iter()).find(|v| !v.is_finite()) {
        return Err(MotionError::InvalidParam {
            field: "targets",
            value: *v,
            allowed: "finite",
        });
    }
    let n = params.n_basis;
    let basis = Basis::for_params(params);
    let mut ata = DMatrix::<f64>::zeros(n, n);
    let mut atb = DVector::<f64>::zeros(n);
    let mut row = vec![0.0; n];
    for (&st, &ft) in s.iter().zip(f) {
        basis.psi(st, &mut row);
        for i in 0..n {
            let ri = row[i] * st;
            atb[i] += ri * ft;
            for j in 0..n {
                ata[(i, j)] += ri * row[j] * st;
            }
        }
    }
    let mean_diag = ata.trace() / n as f64;
    let ridge = 1e-9 * mean_diag.max(1e-300);
    for i in 0..n {
        ata[(i, i)] += ridge;
    }
    let chol = ata.cholesky().ok_or_else(|| {
        MotionError::Degenerate("least-squares normal equations are not positive definite".into())
    })?;
    Ok(chol.solve(&atb).iter().copied().collect())
}

/// Kinematic state of a `D`-axis DMP after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianState<const D: usize> {
    /// Position (m).
    pub position: SVector<f64, D>,
    /// Velocity (m/s).
    pub velocity: SVector<f64, D>,
    /// Acceleration (m/s²).
    pub acceleration: SVector<f64, D>,
}

/// One [`Dmp`] per Cartesian axis sharing parameters and timing (D = 3 for positions). All
/// axes run on the same phase s, so the basis of eq. 4 is evaluated once per step for all of them.
#[derive(Debug, Clone)]
pub struct CartesianDmp<const D: usize> {
    axes: [Dmp; D],
    /// Unnormalized basis values of the current step (kept here so a step initializes nothing).
    basis_buf: [f64; MAX_BASIS],
}

impl<const D: usize> CartesianDmp<D> {
    /// A D-axis DMP from the per-axis weights.
    pub fn new(params: DmpParams, weights: &[Vec<f64>; D]) -> Result<Self, MotionError> {
        params.validate()?;
        let mut axes: [Option<Dmp>; D] = std::array::from_fn(|_| None);
        for (slot, w) in axes.iter_mut().zip(weights.iter()) {
            *slot = Some(Dmp::new(params, w)?);
        }
        Ok(Self {
            axes: axes.map(|a| a.expect("every slot was filled above")),
            basis_buf: [0.0; MAX_BASIS],
        })
    }

    /// The per-axis DMPs.
    pub fn axes(&self) -> &[Dmp; D] {
        &self.axes
    }

    /// Restarts at rest at `start` towards `goal`.
    pub fn reset(
        &mut self,
        start: &SVector<f64, D>,
        goal: &SVector<f64, D>,
    ) -> Result<(), MotionError> {
        for (i, a) in self.axes.iter_mut().enumerate() {
            a.reset(start[i], goal[i])?;
        }
        Ok(())
    }

    /// Moves the goal of every axis (Fig. 10).
    pub fn set_goal(&mut self, goal: &SVector<f64, D>) -> Result<(), MotionError> {
        if let Some(v) = goal.iter().find(|v| !v.is_finite()) {
            return Err(MotionError::InvalidParam {
                field: "goal",
                value: *v,
                allowed: "finite",
            });
        }
        for (i, a) in self.axes.iter_mut().enumerate() {
            a.set_goal(goal[i])?;
        }
        Ok(())
    }

    /// Current goal.
    pub fn goal(&self) -> SVector<f64, D> {
        SVector::from_fn(|i, _| self.axes[i].goal())
    }

    /// Changes τ_s of every axis (continuous position and velocity).
    pub fn set_tau_s(&mut self, tau_s: f64) -> Result<(), MotionError> {
        positive("tau_s", tau_s)?;
        for a in self.axes.iter_mut() {
            a.set_tau_s(tau_s)?;
        }
        Ok(())
    }

    /// Canonical phase s (the same on every axis).
    pub fn phase(&self) -> f64 {
        self.axes.first().map_or(0.0, Dmp::phase)
    }

    /// Overwrites position and velocity of every axis (the obstacle projection of
    /// [`crate::obstacle`]); phase, goal and start are kept.
    pub(crate) fn set_state(&mut self, position: &SVector<f64, D>, velocity: &SVector<f64, D>) {
        for (i, a) in self.axes.iter_mut().enumerate() {
            a.set_state(position[i], velocity[i]);
        }
    }

    /// Current state.
    pub fn state(&self) -> CartesianState<D> {
        let st: [AxisState; D] = std::array::from_fn(|i| self.axes[i].state());
        pack(&st)
    }

    /// Advances every axis by `dt_s` (allocation-free).
    pub fn step(&mut self, dt_s: f64) -> Result<CartesianState<D>, MotionError> {
        self.step_coupled(dt_s, &[0.0; D])
    }

    /// [`CartesianDmp::step`] with a coupling acceleration per axis (m/s², added to ẍ and held
    /// over the step; see [`Dmp::step_coupled`]), e.g. the obstacle term of
    /// [`crate::obstacle::coupling_m_s2`].
    pub fn step_coupled(
        &mut self,
        dt_s: f64,
        coupling_m_s2: &[f64; D],
    ) -> Result<CartesianState<D>, MotionError> {
        if let Some(c) = coupling_m_s2.iter().find(|c| !c.is_finite()) {
            return Err(MotionError::InvalidParam {
                field: "coupling_m_s2",
                value: *c,
                allowed: "finite",
            });
        }
        let Some(first) = self.axes.first_mut() else {
            return Ok(self.state());
        };
        // Every axis shares τ_s and was reset together, so all phases are equal.
        let s1 = first.prepare(dt_s)?;
        let n = first.params.n_basis;
        let sum = first.basis.raw(s1, &mut self.basis_buf[..n]);
        let scale = s1 / sum;
        let mut st = [AxisState::default(); D];
        for ((o, a), c) in st.iter_mut().zip(self.axes.iter_mut()).zip(coupling_m_s2) {
            a.prepare(dt_s)?;
            let acc: f64 = a.weights[..n]
                .iter()
                .zip(&self.basis_buf[..n])
                .map(|(w, g)| w * g)
                .sum();
            a.advance(s1, acc * scale, *c);
            *o = a.state();
        }
        Ok(pack(&st))
    }
}

fn pack<const D: usize>(st: &[AxisState; D]) -> CartesianState<D> {
    CartesianState {
        position: SVector::from_fn(|i, _| st[i].position),
        velocity: SVector::from_fn(|i, _| st[i].velocity),
        acceleration: SVector::from_fn(|i, _| st[i].acceleration),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_prng::SplitMix64;

    fn random_weights(seed: u64, n: usize, scale: f64) -> Vec<f64> {
        let mut r = SplitMix64::new(seed);
        (0..n).map(|_| scale * r.normal()).collect()
    }

    #[test]
    fn validate_names_field() {
        let p = DmpParams {
            d1: -1.0,
            ..Default::default()
        };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("d1") && e.contains("> 0"), "{e}");
        let p = DmpParams {
            n_basis: 1,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("n_basis"));
        assert!(DmpParams::paper_printed().validate().is_ok());
        let d = DmpParams::default();
        assert!(
            (d.d2 * d.d2 - 4.0 * d.d1).abs() < 1e-12,
            "critically damped"
        );
    }

    #[test]
    fn basis_is_partition_of_unity_and_matches_direct_formula() {
        for spacing in [CentreSpacing::Phase, CentreSpacing::Time] {
            for n in [2, 5, 10, 33] {
                let b = Basis::with_spacing(n, spacing, 25.0 / 3.0);
                let mut psi = vec![0.0; n];
                for k in 0..=100 {
                    let s = k as f64 / 100.0;
                    b.psi(s, &mut psi);
                    let g: Vec<f64> = (0..n)
                        .map(|i| (-(s - b.centre(i)).powi(2) / (2.0 * b.variance(i))).exp())
                        .collect();
                    let sum: f64 = g.iter().sum();
                    for i in 0..n {
                        assert!(
                            (psi[i] - g[i] / sum).abs() < 1e-12,
                            "{spacing:?} n {n} s {s} i {i}"
                        );
                    }
                    assert!((psi.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn time_spaced_centres_cover_the_whole_duration() {
        let p = DmpParams::default();
        let b = Basis::for_params(&p);
        for i in 0..p.n_basis {
            let t = i as f64 / (p.n_basis - 1) as f64;
            assert!((b.centre(i) - p.phase(t)).abs() < 1e-15);
        }
        // Late in the motion (s ≈ 1e-3) the basis still resolves: the function centred nearest
        // to t = 0.8 dominates there, not the one at s = 0.
        let mut psi = vec![0.0; p.n_basis];
        b.psi(p.phase(0.8), &mut psi);
        let top = (0..p.n_basis)
            .max_by(|&i, &j| psi[i].total_cmp(&psi[j]))
            .unwrap();
        assert_eq!(top, 7, "{psi:?}");
    }

    #[test]
    fn fused_forcing_matches_basis() {
        for b in [Basis::new(10), Basis::for_params(&DmpParams::default())] {
            let w = random_weights(5, 10, 1.0);
            let mut psi = vec![0.0; 10];
            for k in 0..=200 {
                let s = k as f64 / 200.0;
                b.psi(s, &mut psi);
                let direct: f64 = w.iter().zip(&psi).map(|(w, p)| w * p).sum::<f64>() * s;
                assert!((b.forcing(&w, s) - direct).abs() < 1e-12, "s {s}");
            }
        }
    }

    #[test]
    fn zero_weights_converge_to_goal_without_overshoot() {
        let mut d = Dmp::new(DmpParams::default(), &[0.0; 10]).unwrap();
        d.reset(0.2, 0.5).unwrap();
        let mut max = f64::MIN;
        for _ in 0..3000 {
            max = max.max(d.step(0.001).unwrap().position);
        }
        assert!((d.state().position - 0.5).abs() < 1e-6);
        assert!(
            max <= 0.5 + 1e-9,
            "critically damped: no overshoot, max {max}"
        );
    }

    #[test]
    fn paper_printed_gains_still_drift_after_two_seconds() {
        let mut d = Dmp::new(DmpParams::paper_printed(), &[0.0; 10]).unwrap();
        d.reset(0.0, 1.0).unwrap();
        for _ in 0..2000 {
            d.step(0.001).unwrap();
        }
        assert!((d.state().position - 1.0).abs() > 1e-3);
    }

    #[test]
    fn integrator_is_dt_independent() {
        let w = random_weights(1, 10, 0.3);
        let mut fine = Dmp::new(DmpParams::default(), &w).unwrap();
        let mut coarse = fine.clone();
        fine.reset(0.1, 0.4).unwrap();
        coarse.reset(0.1, 0.4).unwrap();
        for _ in 0..1000 {
            fine.step(0.001).unwrap();
        }
        for _ in 0..50 {
            coarse.step(0.02).unwrap();
        }
        let (a, b) = (fine.state(), coarse.state());
        assert!((a.position - b.position).abs() < 2e-4, "{a:?} {b:?}");
        // A huge step stays bounded (exact linear propagation).
        let mut big = fine.clone();
        big.reset(0.1, 0.4).unwrap();
        let st = big.step(5.0).unwrap();
        assert!(
            st.position.is_finite() && (0.0..=0.5).contains(&st.position),
            "{st:?}"
        );
        let st = big.step(5.0).unwrap();
        assert!((st.position - 0.4).abs() < 1e-3, "{st:?}");
        assert!(big.step(0.0).is_err() && big.step(f64::NAN).is_err());
    }

    #[test]
    fn learned_from_own_rollout_reproduces_it() {
        let p = DmpParams::default();
        let w = random_weights(2, 10, 0.5);
        let mut d = Dmp::new(p, &w).unwrap();
        d.reset(0.3, 0.6).unwrap();
        let dt = 0.001;
        let traj: Vec<f64> = d
            .rollout(dt, 2000)
            .unwrap()
            .iter()
            .map(|s| s.position)
            .collect();
        let sub: Vec<f64> = traj.iter().step_by(5).copied().collect();
        let t = forcing_targets(&p, &sub, 5.0 * dt).unwrap();
        let w2 = fit_weights(&p, &t.s, &t.f).unwrap();
        let mut d2 = Dmp::new(p, &w2).unwrap();
        d2.reset(t.start, t.goal).unwrap();
        let rep: Vec<f64> = d2
            .rollout(dt, 2000)
            .unwrap()
            .iter()
            .map(|s| s.position)
            .collect();
        let err = traj
            .iter()
            .zip(&rep)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let amp = traj.iter().fold(f64::MIN, |m, x| m.max(*x))
            - traj.iter().fold(f64::MAX, |m, x| m.min(*x));
        assert!(err < 2e-3 * amp, "max error {err} amplitude {amp}");
    }

    #[test]
    fn goal_change_is_continuous_and_converges() {
        let w = random_weights(3, 10, 0.3);
        let mut c =
            CartesianDmp::<3>::new(DmpParams::default(), &[w.clone(), w.clone(), w]).unwrap();
        c.reset(
            &SVector::from([0.6, 0.4, 0.1]),
            &SVector::from([0.7, 0.2, 0.15]),
        )
        .unwrap();
        let dt = 0.001;
        let mut prev = c.state();
        for k in 0..4000 {
            if k == 400 {
                c.set_goal(&SVector::from([0.65, 0.1, 0.2])).unwrap();
            }
            let st = c.step(dt).unwrap();
            // Position and velocity change by at most what bounded derivatives allow in one step.
            assert!(
                (st.position - prev.position).norm()
                    <= prev.velocity.norm() * dt + 1e-3 * dt + 1e-9 + 0.5 * 50.0 * dt * dt
            );
            assert!(
                (st.velocity - prev.velocity).norm() < 0.05,
                "velocity jump at step {k}"
            );
            prev = st;
        }
        assert!((prev.position - SVector::from([0.65, 0.1, 0.2])).norm() < 1e-5);
    }

    #[test]
    fn cartesian_step_equals_per_axis_steps() {
        let p = DmpParams::default();
        let w = [
            random_weights(6, 10, 0.4),
            random_weights(7, 10, 0.4),
            random_weights(8, 10, 0.4),
        ];
        let mut c = CartesianDmp::<3>::new(p, &w).unwrap();
        let (a, b) = (
            SVector::from([0.6, 0.4, 0.1]),
            SVector::from([0.7, 0.2, 0.15]),
        );
        c.reset(&a, &b).unwrap();
        let mut single: Vec<Dmp> = (0..3).map(|i| Dmp::new(p, &w[i]).unwrap()).collect();
        for (i, d) in single.iter_mut().enumerate() {
            d.reset(a[i], b[i]).unwrap();
        }
        for _ in 0..1500 {
            let st = c.step(0.001).unwrap();
            for (i, d) in single.iter_mut().enumerate() {
                let s = d.step(0.001).unwrap();
                assert!((s.position - st.position[i]).abs() < 1e-12);
                assert!((s.acceleration - st.acceleration[i]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn time_scaling_slows_the_motion_continuously() {
        let w = random_weights(4, 10, 0.3);
        let p = DmpParams::default();
        let mut a = Dmp::new(p, &w).unwrap();
        a.reset(0.0, 1.0).unwrap();
        let mut slow = Dmp::new(DmpParams { tau_s: 2.0, ..p }, &w).unwrap();
        slow.reset(0.0, 1.0).unwrap();
        // τ_s = 2 traverses the same path at half speed: x_slow(2t) = x(t).
        let fast: Vec<f64> = a
            .rollout(0.001, 1000)
            .unwrap()
            .iter()
            .map(|s| s.position)
            .collect();
        let sl: Vec<f64> = slow
            .rollout(0.001, 2000)
            .unwrap()
            .iter()
            .map(|s| s.position)
            .collect();
        for k in 0..=1000 {
            assert!((fast[k] - sl[2 * k]).abs() < 1e-4, "k {k}");
        }
        // Changing τ_s mid-motion keeps position and velocity.
        let mut m = Dmp::new(p, &w).unwrap();
        m.reset(0.0, 1.0).unwrap();
        for _ in 0..300 {
            m.step(0.001).unwrap();
        }
        let before = m.state();
        m.set_tau_s(3.0).unwrap();
        let after = m.state();
        assert_eq!(before.position, after.position);
        assert!((before.velocity - after.velocity).abs() < 1e-12);
        for _ in 0..20000 {
            m.step(0.001).unwrap();
        }
        assert!((m.state().position - 1.0).abs() < 1e-5);
        assert!(m.set_tau_s(0.0).is_err());
    }

    #[test]
    fn start_equal_goal_is_sound() {
        let p = DmpParams::default();
        let x = vec![0.3; 101];
        let t = forcing_targets(&p, &x, 0.01).unwrap();
        assert!(t.f.iter().all(|f| f.abs() < 1e-12));
        let w = fit_weights(&p, &t.s, &t.f).unwrap();
        assert!(w.iter().all(|w| w.abs() < 1e-9));
    }

    #[test]
    fn bad_weights_rejected() {
        assert!(Dmp::new(DmpParams::default(), &[0.0; 3]).is_err());
        let mut w = vec![0.0; 10];
        w[2] = f64::INFINITY;
        assert!(Dmp::new(DmpParams::default(), &w).is_err());
    }
}
