//! Orientation DMP on the unit quaternion (Ude, Nemec, Petrič & Morimoto 2014, "Orientation in
//! Cartesian space dynamic movement primitives", ICRA), in the goal-offset form of the position
//! DMP of [`crate::dmp`] so that the forcing term is learned, pooled and fitted per component
//! exactly like a position axis.
//!
//! # Equations
//!
//! With the DMP constants of [`DmpParams`] (d1 = α_z β_z, d2 = α_z, α_s, τ_s), the goal g, the
//! start q_0, η = τ_s ω (ω the spatial angular velocity, q̇ = ½ ω ∗ q) and the half-angle
//! logarithm of [`crate::quaternion`] (so 2 log is the rotation vector):
//!
//! ```text
//! e(q)  = 2 log(g ∗ q̄)                      orientation error, rad (world frame)
//! e_0   = 2 log(g ∗ q̄_0)                    the error at the start
//! τ η̇  = d1 (e(q) − e_0 s + f(s)) − d2 η     i.e. α_z(β_z e(q) − η) + α_z β_z (f(s) − e_0 s)
//! τ q̇  = ½ η ∗ q                             integrated as q ← exp(h/(2τ) η) ∗ q
//! τ ṡ  = −α_s s                              the canonical system shared with dmp.rs
//! f_j(s) = Σ_i w_ji ψ_i(s) s / Σ_i ψ_i(s),  j = 1, 2, 3   (eq. 3–4, the same `Basis`)
//! ```
//!
//! This is Ude et al.'s τ η̇ = α_z(β_z 2 log(g ∗ q̄) − η) + f(s) with the forcing term written
//! as in eq. 1 of the position DMP (Hoffmann et al. 2009's form): Ude's f is scaled by
//! D_o = diag(2 log(g ∗ q̄_0)), which is singular for any component the start-to-goal rotation
//! does not have (a pure wrist turn about z cannot learn x and y) and flips sign with the goal;
//! the unscaled f in radians with the −e_0 s offset has neither problem and fits with
//! [`crate::dmp::fit_weights`] unchanged. No goal filter is needed: η is an integrated state,
//! so a new goal ([`OrientationDmp::set_goal`]) moves only e(q) and e_0 and steps the angular
//! *acceleration*, never ω, and the unscaled forcing term stays what was learned.
//!
//! The logarithm takes the shortest rotation (w ≥ 0 representative), so q, −q, g and −g are
//! interchangeable and nothing jumps when a quaternion's sign flips across ±180°. (A start whose
//! rotation to the goal is more than 180° is therefore reached the short way.)
//!
//! # Learning
//!
//! From one demonstration's samples q_k every dt from t = 0 (normalized and resampled, e.g. by
//! [`crate::quaternion::normalize_orientations`]), ω_k and ω̇_k by second-order finite
//! differences (see [`angular_velocities`]), and
//! f*_k = (τ² ω̇_k + d2 τ ω_k)/d1 − e(q_k) + e_0 s_k with q_0, g its first and last samples
//! ([`orientation_forcing_targets`], the analogue of [`crate::dmp::forcing_targets`]). Each of
//! the three components is then pooled over demonstrations and fitted like a position axis.
//!
//! # Integration
//!
//! Velocity Verlet per sub-step h ≤ 0.002 τ_s (one sub-step per 1 ms tick for τ_s ≥ 0.5 s):
//! a half kick of η with the error and force at the start, the exponential-map drift of q over
//! the whole sub-step with the mid-step η, and a second half kick with the error and force at
//! the end, its damping implicit. Second-order accurate, q stays a unit quaternion, nothing
//! allocates.

use nalgebra::{UnitQuaternion, Vector3};

use crate::dmp::{Basis, DmpParams, MAX_BASIS, gradient, positive};
use crate::error::MotionError;
use crate::quaternion::{angular_distance_rad, exp_map, rotation_vector};

/// Largest integration sub-step as a fraction of τ_s.
const SUBSTEP_PER_TAU: f64 = 0.002;

/// Most sub-steps one call of [`OrientationDmp::step`] may take (dt_s ≤ 200 τ_s).
const MAX_SUBSTEPS: f64 = 100_000.0;

/// State of an [`OrientationDmp`] after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationState {
    /// Orientation q (unit quaternion, world from tool).
    pub q: UnitQuaternion<f64>,
    /// Spatial angular velocity ω = η/τ_s (rad/s, world frame).
    pub omega_rad_s: Vector3<f64>,
    /// Spatial angular acceleration ω̇ = η̇/τ_s (rad/s², world frame) at this state.
    pub omega_dot_rad_s2: Vector3<f64>,
    /// Canonical phase s.
    pub phase: f64,
}

#[derive(Debug, Clone, Copy)]
struct SubstepCache {
    dt_s: f64,
    tau_s: f64,
    n: usize,
    /// h/(2τ) for the sub-step h = dt/n.
    half_h_over_tau: f64,
    /// exp(−α_s h/τ).
    decay: f64,
}

impl SubstepCache {
    fn new(p: &DmpParams, dt_s: f64, tau_s: f64) -> Self {
        let n = (dt_s / (SUBSTEP_PER_TAU * tau_s)).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        Self {
            dt_s,
            tau_s,
            n,
            half_h_over_tau: 0.5 * h / tau_s,
            decay: (-p.alpha_s * h / tau_s).exp(),
        }
    }
}

/// Orientation DMP (see the module doc for the equations), stepped online.
#[derive(Debug, Clone)]
pub struct OrientationDmp {
    params: DmpParams,
    basis: Basis,
    weights: [[f64; MAX_BASIS]; 3],
    q0: UnitQuaternion<f64>,
    goal: UnitQuaternion<f64>,
    q: UnitQuaternion<f64>,
    /// η = τ_s ω.
    eta: Vector3<f64>,
    s: f64,
    /// e_0 = 2 log(g ∗ q̄_0) scaled by [`DmpParams::start_goal_term`].
    e0: Vector3<f64>,
    /// e(q) = 2 log(g ∗ q̄) at the current q.
    e_now: Vector3<f64>,
    /// f(s) at the current phase.
    f_now: Vector3<f64>,
    cache: SubstepCache,
}

fn check_quaternion(field: &'static str, q: &UnitQuaternion<f64>) -> Result<(), MotionError> {
    let c = q.coords;
    if let Some(v) = c.iter().find(|v| !v.is_finite()) {
        return Err(MotionError::InvalidParam {
            field,
            value: *v,
            allowed: "a finite unit quaternion",
        });
    }
    let n = c.norm();
    if (n - 1.0).abs() > 1e-6 {
        return Err(MotionError::InvalidParam {
            field,
            value: n,
            allowed: "a unit quaternion (norm within 1e-6 of 1)",
        });
    }
    Ok(())
}

impl OrientationDmp {
    /// An orientation DMP with per-component weights (each of length n_basis), at rest at the
    /// identity with the identity as goal.
    pub fn new(params: DmpParams, weights: &[Vec<f64>; 3]) -> Result<Self, MotionError> {
        params.validate()?;
        let mut w = [[0.0; MAX_BASIS]; 3];
        for (dst, src) in w.iter_mut().zip(weights) {
            if src.len() != params.n_basis {
                return Err(MotionError::InvalidParam {
                    field: "weights.len",
                    value: src.len() as f64,
                    allowed: "equal to n_basis",
                });
            }
            if let Some(v) = src.iter().find(|v| !v.is_finite()) {
                return Err(MotionError::InvalidParam {
                    field: "weights",
                    value: *v,
                    allowed: "finite",
                });
            }
            dst[..src.len()].copy_from_slice(src);
        }
        let basis = Basis::for_params(&params);
        let mut d = Self {
            params,
            basis,
            weights: w,
            q0: UnitQuaternion::identity(),
            goal: UnitQuaternion::identity(),
            q: UnitQuaternion::identity(),
            eta: Vector3::zeros(),
            s: 1.0,
            e0: Vector3::zeros(),
            e_now: Vector3::zeros(),
            f_now: Vector3::zeros(),
            cache: SubstepCache::new(&params, 1e-3, params.tau_s),
        };
        d.f_now = d.forcing(1.0);
        Ok(d)
    }

    /// Parameters (τ_s reflects the latest [`OrientationDmp::set_tau_s`]).
    pub fn params(&self) -> &DmpParams {
        &self.params
    }

    /// Weights of component `j` (0, 1, 2 = x, y, z of the rotation vector); empty for j > 2.
    pub fn weights(&self, j: usize) -> &[f64] {
        self.weights
            .get(j)
            .map_or(&[], |w| &w[..self.params.n_basis])
    }

    /// f(s) of the three components, the basis evaluated once for all of them.
    fn forcing(&self, s: f64) -> Vector3<f64> {
        let n = self.params.n_basis;
        if n == 0 {
            return Vector3::zeros();
        }
        let mut buf = [0.0; MAX_BASIS];
        let sum = self.basis.raw(s, &mut buf[..n]);
        Vector3::from_fn(|j, _| {
            let acc: f64 = self.weights[j][..n]
                .iter()
                .zip(&buf[..n])
                .map(|(w, g)| w * g)
                .sum();
            acc / sum * s
        })
    }

    /// Restarts at rest at `q0` towards `goal`, phase s = 1 (either sign of each is fine).
    pub fn reset(
        &mut self,
        q0: &UnitQuaternion<f64>,
        goal: &UnitQuaternion<f64>,
    ) -> Result<(), MotionError> {
        check_quaternion("q0", q0)?;
        check_quaternion("goal", goal)?;
        self.q0 = *q0;
        self.goal = *goal;
        self.q = *q0;
        self.eta = Vector3::zeros();
        self.s = 1.0;
        self.e_now = rotation_vector(&(goal * q0.inverse()));
        self.e0 = self.e_now * self.params.start_goal_term;
        self.f_now = self.forcing(1.0);
        Ok(())
    }

    /// Moves the goal mid-motion. q and η (so ω) are untouched; only the error terms e(q) and
    /// e_0 follow the new goal, which steps the angular acceleration, not the velocity.
    pub fn set_goal(&mut self, goal: &UnitQuaternion<f64>) -> Result<(), MotionError> {
        check_quaternion("goal", goal)?;
        self.goal = *goal;
        self.e0 = rotation_vector(&(goal * self.q0.inverse())) * self.params.start_goal_term;
        self.e_now = rotation_vector(&(goal * self.q.inverse()));
        Ok(())
    }

    /// Current goal g.
    pub fn goal(&self) -> UnitQuaternion<f64> {
        self.goal
    }

    /// Start q_0 of the current motion.
    pub fn start(&self) -> UnitQuaternion<f64> {
        self.q0
    }

    /// Changes τ_s mid-motion keeping q and the physical ω (η = τ_s ω is rescaled).
    pub fn set_tau_s(&mut self, tau_s: f64) -> Result<(), MotionError> {
        positive("tau_s", tau_s)?;
        self.eta *= tau_s / self.params.tau_s;
        self.params.tau_s = tau_s;
        Ok(())
    }

    /// Canonical phase s.
    pub fn phase(&self) -> f64 {
        self.s
    }

    /// Current state.
    pub fn state(&self) -> OrientationState {
        let tau = self.params.tau_s;
        // τ_s η̇ is the transformation system's right-hand side at the current state.
        let eta_dot_tau = self.params.d1 * (self.e_now - self.e0 * self.s + self.f_now)
            - self.params.d2 * self.eta;
        OrientationState {
            q: self.q,
            omega_rad_s: self.eta / tau,
            omega_dot_rad_s2: eta_dot_tau / (tau * tau),
            phase: self.s,
        }
    }

    /// Advances by `dt_s` seconds (allocation-free; any 0 < dt_s ≤ 200 τ_s).
    pub fn step(&mut self, dt_s: f64) -> Result<OrientationState, MotionError> {
        positive("dt_s", dt_s)?;
        let tau = self.params.tau_s;
        if dt_s / (SUBSTEP_PER_TAU * tau) > MAX_SUBSTEPS {
            return Err(MotionError::InvalidParam {
                field: "dt_s",
                value: dt_s,
                allowed: "at most 200 tau_s",
            });
        }
        if self.cache.dt_s != dt_s || self.cache.tau_s != tau {
            self.cache = SubstepCache::new(&self.params, dt_s, tau);
        }
        let c = self.cache;
        let (d1, d2) = (self.params.d1, self.params.d2);
        for _ in 0..c.n {
            let a0 = d1 * (self.e_now - self.e0 * self.s + self.f_now) - d2 * self.eta;
            let eta_half = self.eta + a0 * c.half_h_over_tau;
            self.q = UnitQuaternion::new_normalize(
                (exp_map(&(eta_half * c.half_h_over_tau)) * self.q).into_inner(),
            );
            let s1 = self.s * c.decay;
            let f1 = self.forcing(s1);
            let e1 = rotation_vector(&(self.goal * self.q.inverse()));
            self.eta = (eta_half + d1 * (e1 - self.e0 * s1 + f1) * c.half_h_over_tau)
                / (1.0 + d2 * c.half_h_over_tau);
            self.s = s1;
            self.f_now = f1;
            self.e_now = e1;
        }
        Ok(self.state())
    }

    /// Rolls out `n` steps of `dt_s` from the current state; element 0 is the current state.
    pub fn rollout(&mut self, dt_s: f64, n: usize) -> Result<Vec<OrientationState>, MotionError> {
        let mut out = Vec::with_capacity(n + 1);
        out.push(self.state());
        for _ in 0..n {
            out.push(self.step(dt_s)?);
        }
        Ok(out)
    }
}

/// Spatial angular velocities ω_k (rad/s) of orientations sampled every `dt_s`, by the
/// finite-difference stencils of [`gradient`] applied in the chart r_j = 2 log(q_j ∗ q̄_k)
/// centred at each sample (dr/dt = ω at r = 0): central (q_{k+1}, q_{k−1}) in the interior,
/// second-order one-sided at the ends. The chart uses the shortest-rotation logarithm, so the
/// samples' signs do not matter (unwrapped or not); consecutive samples must be less than 90°
/// apart.
pub fn angular_velocities(
    qs: &[UnitQuaternion<f64>],
    dt_s: f64,
) -> Result<Vec<Vector3<f64>>, MotionError> {
    positive("dt_s", dt_s)?;
    let n = qs.len();
    if n < 3 {
        return Err(MotionError::InvalidParam {
            field: "orientation samples",
            value: n as f64,
            allowed: ">= 3",
        });
    }
    for q in qs {
        check_quaternion("orientation sample", q)?;
    }
    for w in qs.windows(2) {
        let step = angular_distance_rad(&w[0], &w[1]);
        if step >= 0.5 * std::f64::consts::PI {
            return Err(MotionError::InvalidParam {
                field: "orientation step between samples (rad)",
                value: step,
                allowed: "< pi/2 (resample more densely)",
            });
        }
    }
    let r = |j: usize, k: usize| rotation_vector(&(qs[j] * qs[k].inverse()));
    let mut w = Vec::with_capacity(n);
    w.push((4.0 * r(1, 0) - r(2, 0)) / (2.0 * dt_s));
    for k in 1..n - 1 {
        w.push((r(k + 1, k) - r(k - 1, k)) / (2.0 * dt_s));
    }
    w.push((-4.0 * r(n - 2, n - 1) + r(n - 3, n - 1)) / (2.0 * dt_s));
    Ok(w)
}

/// Per-component forcing targets of one orientation demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationTargets {
    /// Phase s_k = exp(−α_s t_k / τ_s) at each sample.
    pub s: Vec<f64>,
    /// f*_j(s_k) for the components j = x, y, z of the rotation vector (rad).
    pub f: [Vec<f64>; 3],
    /// Start q_0 (first sample).
    pub start: UnitQuaternion<f64>,
    /// Goal g (last sample).
    pub goal: UnitQuaternion<f64>,
}

/// f*(s) of the orientation DMP for orientations `qs` sampled every `dt_s` from t = 0, with q_0
/// the first and g the last sample: f* = (τ² ω̇ + d2 τ ω)/d1 − 2 log(g ∗ q̄) + 2 log(g ∗ q̄_0) s,
/// ω from [`angular_velocities`] and ω̇ its [`gradient`] per component.
pub fn orientation_forcing_targets(
    params: &DmpParams,
    qs: &[UnitQuaternion<f64>],
    dt_s: f64,
) -> Result<OrientationTargets, MotionError> {
    params.validate()?;
    let w = angular_velocities(qs, dt_s)?;
    let wd: [Vec<f64>; 3] = std::array::from_fn(|j| {
        let c: Vec<f64> = w.iter().map(|v| v[j]).collect();
        gradient(&c, dt_s)
    });
    let (q0, g) = (qs[0], qs[qs.len() - 1]);
    let e0 = rotation_vector(&(g * q0.inverse())) * params.start_goal_term;
    let tau = params.tau_s;
    let mut s = Vec::with_capacity(qs.len());
    let mut f: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(qs.len()));
    for (k, q) in qs.iter().enumerate() {
        let sk = params.phase(k as f64 * dt_s);
        s.push(sk);
        let e = rotation_vector(&(g * q.inverse()));
        for j in 0..3 {
            f[j].push(
                (tau * tau * wd[j][k] + params.d2 * tau * w[k][j]) / params.d1 - e[j] + e0[j] * sk,
            );
        }
    }
    Ok(OrientationTargets {
        s,
        f,
        start: q0,
        goal: g,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dmp::fit_weights;
    use crate::quaternion::{from_rotation_vector, mean_quaternion, slerp};
    use lfd_prng::SplitMix64;
    use std::f64::consts::PI;

    fn min_jerk(u: f64) -> f64 {
        let t = u.clamp(0.0, 1.0);
        t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    }

    fn neg(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        UnitQuaternion::new_unchecked(-q.into_inner())
    }

    /// 101 samples over 1 s: a minimum-jerk slerp from `q0` to `g` followed, in the tool frame,
    /// by a wrist turn of `wrist_rad`·sin²(πu) about the tool z axis; rotation-vector noise of
    /// `noise_rad` and a random sign per sample when a PRNG is given.
    fn demo(
        q0: &UnitQuaternion<f64>,
        g: &UnitQuaternion<f64>,
        wrist_rad: f64,
        noise: Option<(&mut SplitMix64, f64)>,
    ) -> Vec<UnitQuaternion<f64>> {
        let mut noise = noise;
        (0..=100)
            .map(|k| {
                let u = k as f64 / 100.0;
                let turn = wrist_rad * (PI * u).sin().powi(2);
                let q =
                    slerp(q0, g, min_jerk(u)) * from_rotation_vector(&Vector3::new(0.0, 0.0, turn));
                match noise.as_mut() {
                    Some((r, sigma)) => {
                        let n = Vector3::new(r.normal(), r.normal(), r.normal()) * *sigma;
                        let q = from_rotation_vector(&n) * q;
                        if r.next_f64() < 0.5 { neg(&q) } else { q }
                    }
                    None => q,
                }
            })
            .collect()
    }

    struct Learned {
        weights: [Vec<f64>; 3],
        start: UnitQuaternion<f64>,
        goal: UnitQuaternion<f64>,
    }

    /// What learning.rs does per axis with `Method::Lsm`: targets of every demonstration, their
    /// mean per component, `fit_weights`; start and goal the mean orientations.
    fn learn(p: &DmpParams, demos: &[Vec<UnitQuaternion<f64>>]) -> Learned {
        let t: Vec<OrientationTargets> = demos
            .iter()
            .map(|d| orientation_forcing_targets(p, d, 0.01).unwrap())
            .collect();
        let n = t[0].s.len();
        let weights = std::array::from_fn(|j| {
            let mean: Vec<f64> = (0..n)
                .map(|k| t.iter().map(|t| t.f[j][k]).sum::<f64>() / t.len() as f64)
                .collect();
            fit_weights(p, &t[0].s, &mean).unwrap()
        });
        let starts: Vec<_> = t.iter().map(|t| t.start).collect();
        let goals: Vec<_> = t.iter().map(|t| t.goal).collect();
        Learned {
            weights,
            start: mean_quaternion(&starts).unwrap(),
            goal: mean_quaternion(&goals).unwrap(),
        }
    }

    /// Rollout over `duration_s` at `dt_s`, sampled every 10 ms.
    fn rollout_10ms(
        d: &mut OrientationDmp,
        dt_s: f64,
        duration_s: f64,
    ) -> Vec<UnitQuaternion<f64>> {
        let per = (0.01 / dt_s).round() as usize;
        let n = (duration_s / 0.01).round() as usize;
        let mut out = vec![d.state().q];
        for _ in 0..n {
            for _ in 0..per {
                d.step(dt_s).unwrap();
            }
            out.push(d.state().q);
        }
        out
    }

    fn rms(a: &[UnitQuaternion<f64>], b: &[UnitQuaternion<f64>]) -> f64 {
        (a.iter()
            .zip(b)
            .map(|(x, y)| angular_distance_rad(x, y).powi(2))
            .sum::<f64>()
            / a.len() as f64)
            .sqrt()
    }

    fn scenario() -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
        let q0 = from_rotation_vector(&Vector3::new(0.2, -0.1, 0.3));
        let axis = Vector3::new(0.3, 0.8, -0.5).normalize();
        (q0, from_rotation_vector(&(axis * 1.2)) * q0)
    }

    fn demos(seed: u64) -> (Vec<Vec<UnitQuaternion<f64>>>, Vec<UnitQuaternion<f64>>) {
        let (q0, g) = scenario();
        let mut r = SplitMix64::new(seed);
        let d = (0..4)
            .map(|i| {
                demo(
                    &q0,
                    &g,
                    0.6 * (1.0 + 0.01 * (i as f64 - 1.5)),
                    Some((&mut r, 5e-4)),
                )
            })
            .collect();
        (d, demo(&q0, &g, 0.6, None))
    }

    #[test]
    fn angular_velocity_of_a_known_motion() {
        // q(t) = exp(½ a t²) ∗ q_0 about a fixed axis: ω = a t, ω̇ = a exactly.
        let a = Vector3::new(0.5, -1.0, 2.0);
        let q0 = from_rotation_vector(&Vector3::new(0.1, 0.2, 0.3));
        let qs: Vec<_> = (0..=100)
            .map(|k| {
                let t = k as f64 * 0.01;
                let q = from_rotation_vector(&(a * 0.5 * t * t)) * q0;
                if k % 3 == 0 { neg(&q) } else { q }
            })
            .collect();
        let w = angular_velocities(&qs, 0.01).unwrap();
        let worst = w
            .iter()
            .enumerate()
            .map(|(k, w)| (w - a * (k as f64 * 0.01)).norm())
            .fold(0.0, f64::max);
        println!("angular velocity of a quadratic rotation: worst error {worst:.1e} rad/s");
        assert!(worst < 1e-9, "{worst}");
        assert!(angular_velocities(&qs[..2], 0.01).is_err());
        assert!(angular_velocities(&qs, 0.0).is_err());
        let coarse = [
            qs[0],
            from_rotation_vector(&Vector3::new(2.0, 0.0, 0.0)),
            qs[0],
        ];
        assert!(angular_velocities(&coarse, 0.01).is_err());
    }

    #[test]
    fn learned_from_demonstrations_reproduces_the_rotation() {
        // 20 basis functions: with 10 the wrist turn alone leaves 0.007 rad RMS of representation
        // error (measured noise-free), with 20 0.0002 rad.
        let p = DmpParams {
            n_basis: 20,
            ..DmpParams::default()
        };
        let (demos, nominal) = demos(21);
        let l = learn(&p, &demos);
        let mut d = OrientationDmp::new(p, &l.weights).unwrap();
        d.reset(&l.start, &l.goal).unwrap();
        let rep = rollout_10ms(&mut d, 1e-3, 1.0);
        let per_demo: Vec<f64> = demos.iter().map(|x| rms(&rep, x)).collect();
        let vs_nominal = rms(&rep, &nominal);
        // The same without the forcing term shows the forcing term does the work.
        let mut plain =
            OrientationDmp::new(p, &[vec![0.0; 20], vec![0.0; 20], vec![0.0; 20]]).unwrap();
        plain.reset(&l.start, &l.goal).unwrap();
        let without = rms(&rollout_10ms(&mut plain, 1e-3, 1.0), &nominal);
        println!(
            "reproduction RMS vs each demo {per_demo:.4?} rad, vs the noise-free rotation \
             {vs_nominal:.4} rad (zero weights: {without:.4} rad)"
        );
        assert!(per_demo.iter().all(|e| *e <= 0.01) && vs_nominal <= 0.01);
        assert!(without > 5.0 * vs_nominal);
        // Reaches the goal and stays a unit quaternion.
        for _ in 0..2000 {
            d.step(1e-3).unwrap();
        }
        let end = angular_distance_rad(&d.state().q, &l.goal);
        println!("goal error after 3 s: {end:.1e} rad");
        assert!(end < 1e-6);
        assert!((d.state().q.into_inner().norm() - 1.0).abs() < 1e-12);
    }

    /// Max |Δω| per step over steps [from, to) of a rollout at `dt_s` from the learned model,
    /// with the goal moved to `g2` at t = 0.4 s; also the final goal error.
    fn goal_change_run(l: &Learned, g2: &UnitQuaternion<f64>, dt_s: f64) -> (f64, f64, f64) {
        let mut d = OrientationDmp::new(DmpParams::default(), &l.weights).unwrap();
        d.reset(&l.start, &l.goal).unwrap();
        let n_change = (0.4 / dt_s).round() as usize;
        let n_before = (0.1 / dt_s).round() as usize;
        let mut prev = d.state().omega_rad_s;
        let (mut before, mut at) = (0.0f64, 0.0f64);
        for k in 0..(3.0 / dt_s).round() as usize {
            if k == n_change {
                d.set_goal(g2).unwrap();
                assert_eq!(d.state().omega_rad_s, prev, "set_goal keeps ω");
            }
            let w = d.step(dt_s).unwrap().omega_rad_s;
            let dw = (w - prev).norm();
            if (n_change - n_before..n_change).contains(&k) {
                before = before.max(dw);
            } else if (n_change..n_change + 10).contains(&k) {
                at = at.max(dw);
            }
            prev = w;
        }
        (before, at, angular_distance_rad(&d.state().q, g2))
    }

    #[test]
    fn goal_change_mid_motion_is_continuous_and_reached() {
        let p = DmpParams::default();
        let (demos, _) = demos(22);
        let l = learn(&p, &demos);
        let shift_rad = 0.3;
        let g2 =
            from_rotation_vector(&(Vector3::new(1.0, 0.5, 0.0).normalize() * shift_rad)) * l.goal;
        let (before, at, end) = goal_change_run(&l, &g2, 1e-3);
        let (before_h, at_h, end_h) = goal_change_run(&l, &g2, 5e-4);
        println!(
            "goal change by {shift_rad} rad at 0.4 s: max |Δω| per 1 ms step {before:.4} rad/s in \
             the 100 ms before, {at:.4} rad/s in the 10 steps after; at 0.5 ms steps {before_h:.4} \
             and {at_h:.4} (ratio {:.2}); final error {end:.1e} / {end_h:.1e} rad",
            at_h / at
        );
        // The change steps the angular acceleration by at most d1·Δθ·(1 + s)/τ², so |Δω| per step
        // stays O(dt): bounded by that step plus the acceleration before, and halving with dt
        // (a velocity jump would not shrink with dt).
        let bound = before + p.d1 * shift_rad * 1.1 * 1e-3;
        assert!(at <= bound, "{at} > {bound}");
        assert!((0.4..=0.6).contains(&(at_h / at)), "{at_h} / {at}");
        assert!(end <= 1e-3 && end_h <= 1e-3);
    }

    #[test]
    fn no_artefacts_across_180_degrees() {
        let p = DmpParams::default();
        let rz = |deg: f64| from_rotation_vector(&Vector3::new(0.0, 0.0, deg.to_radians()));
        // The same rotation twice: −30° → 30° about z, and that rotation followed by a half turn
        // about z, i.e. 150° → 210°: the second crosses ±180°, where w changes sign.
        let half_turn = rz(180.0);
        let tilt = |q: UnitQuaternion<f64>| q * from_rotation_vector(&Vector3::new(0.0, 0.15, 0.0));
        let clean = demo(&tilt(rz(-30.0)), &tilt(rz(30.0)), 0.4, None);
        let mut r = SplitMix64::new(23);
        let crossing: Vec<_> = clean
            .iter()
            .map(|q| {
                let q = q * half_turn;
                if r.next_f64() < 0.5 { neg(&q) } else { q }
            })
            .collect();
        let w_signs = crossing.iter().filter(|q| q.w < 0.0).count();
        assert!(
            w_signs > 10 && w_signs < 91,
            "samples of both signs: {w_signs}"
        );
        // Identical forcing targets (the DMP is invariant under q ↦ q ∗ R).
        let ta = orientation_forcing_targets(&p, &clean, 0.01).unwrap();
        let tb = orientation_forcing_targets(&p, &crossing, 0.01).unwrap();
        let dt = (0..3)
            .flat_map(|j| ta.f[j].iter().zip(&tb.f[j]).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        // Rollouts from every sign combination of start and goal coincide with the
        // non-crossing one times the half turn.
        let l = learn(&p, std::slice::from_ref(&crossing));
        let mut reference = OrientationDmp::new(p, &l.weights).unwrap();
        reference.reset(&clean[0], &clean[100]).unwrap();
        let reference = rollout_10ms(&mut reference, 1e-3, 3.0);
        let mut worst_sign = 0.0f64;
        let mut worst_dw = 0.0f64;
        let mut rep = Vec::new();
        for (a, b) in [(false, false), (true, false), (false, true), (true, true)] {
            let q0 = if a { neg(&crossing[0]) } else { crossing[0] };
            let g = if b {
                neg(&crossing[100])
            } else {
                crossing[100]
            };
            let mut d = OrientationDmp::new(p, &l.weights).unwrap();
            d.reset(&q0, &g).unwrap();
            let mut prev = d.state().omega_rad_s;
            let mut path = vec![d.state().q];
            for k in 1..=3000 {
                let st = d.step(1e-3).unwrap();
                worst_dw = worst_dw.max((st.omega_rad_s - prev).norm());
                prev = st.omega_rad_s;
                if k % 10 == 0 {
                    path.push(st.q);
                }
            }
            for (x, y) in path.iter().zip(&reference) {
                worst_sign = worst_sign.max(angular_distance_rad(x, &(y * half_turn)));
            }
            rep = path;
        }
        let err = rms(&rep[..101], &crossing);
        let end = angular_distance_rad(rep.last().unwrap(), &crossing[100]);
        println!(
            "across ±180°: targets differ by {dt:.1e}, sign combinations differ from the \
             non-crossing rollout by {worst_sign:.1e} rad, max |Δω| per step {worst_dw:.4} rad/s, \
             reproduction RMS {err:.4} rad, goal error {end:.1e} rad"
        );
        assert!(dt < 1e-9 && worst_sign < 1e-9);
        assert!(worst_dw < 0.05, "no spike in ω");
        assert!(err <= 0.01 && end <= 1e-3);
        // Without forcing the motion goes the short way (60°), never beyond the two ends.
        let mut d = OrientationDmp::new(p, &[vec![0.0; 10], vec![0.0; 10], vec![0.0; 10]]).unwrap();
        d.reset(&rz(150.0), &neg(&rz(210.0))).unwrap();
        let far = d
            .rollout(1e-3, 3000)
            .unwrap()
            .iter()
            .map(|s| angular_distance_rad(&s.q, &half_turn))
            .fold(0.0, f64::max);
        assert!(far <= 30f64.to_radians() + 1e-9, "{far}");
        assert!(angular_distance_rad(&d.state().q, &rz(210.0)) < 1e-6);
    }

    #[test]
    fn doubled_tau_reaches_a_new_goal_and_scales_time() {
        let p = DmpParams::default();
        let (demos, _) = demos(24);
        let l = learn(&p, &demos);
        // τ = 2: the same rotation at half the pace, q_slow(2t) = q(t).
        let mut fast = OrientationDmp::new(p, &l.weights).unwrap();
        fast.reset(&l.start, &l.goal).unwrap();
        let mut slow = OrientationDmp::new(DmpParams { tau_s: 2.0, ..p }, &l.weights).unwrap();
        slow.reset(&l.start, &l.goal).unwrap();
        let a = rollout_10ms(&mut fast, 1e-3, 1.0);
        let b = rollout_10ms(&mut slow, 1e-3, 2.0);
        let scale = (0..=100)
            .map(|k| angular_distance_rad(&a[k], &b[2 * k]))
            .fold(0.0, f64::max);
        // τ doubled towards a new goal.
        let g2 = from_rotation_vector(&Vector3::new(-0.2, 0.1, 0.35)) * l.goal;
        slow.reset(&l.start, &g2).unwrap();
        slow.rollout(1e-3, 6000).unwrap();
        let end = angular_distance_rad(&slow.state().q, &g2);
        // τ changed mid-motion keeps ω, and the goal is still reached.
        let mut m = OrientationDmp::new(p, &l.weights).unwrap();
        m.reset(&l.start, &l.goal).unwrap();
        m.rollout(1e-3, 300).unwrap();
        let w = m.state().omega_rad_s;
        m.set_tau_s(2.0).unwrap();
        let jump = (m.state().omega_rad_s - w).norm();
        m.rollout(1e-3, 6000).unwrap();
        let end_mid = angular_distance_rad(&m.state().q, &l.goal);
        // Integration is dt-independent to second order and bounded for coarse steps.
        let mut fine = OrientationDmp::new(p, &l.weights).unwrap();
        fine.reset(&l.start, &l.goal).unwrap();
        let mut coarse = fine.clone();
        fine.rollout(1e-4, 5000).unwrap();
        coarse.rollout(0.02, 25).unwrap();
        let dt_dep = angular_distance_rad(&fine.state().q, &coarse.state().q);
        println!(
            "tau x2: max |q_slow(2t) - q(t)| {scale:.1e} rad, new goal error {end:.1e} rad; \
             set_tau_s mid-motion: ω jump {jump:.1e} rad/s, goal error {end_mid:.1e} rad; \
             0.1 ms vs 20 ms steps differ by {dt_dep:.1e} rad after 0.5 s"
        );
        assert!(scale < 1e-4 && end <= 1e-3 && end_mid <= 1e-3);
        assert!(jump < 1e-12 && dt_dep < 1e-3);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = DmpParams::default();
        let z = || vec![0.0; 10];
        assert!(OrientationDmp::new(p, &[z(), z(), vec![0.0; 3]]).is_err());
        assert!(OrientationDmp::new(p, &[z(), vec![f64::NAN; 10], z()]).is_err());
        let mut d = OrientationDmp::new(p, &[z(), z(), z()]).unwrap();
        let bad = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        let e = d
            .reset(&bad, &UnitQuaternion::identity())
            .unwrap_err()
            .to_string();
        assert!(e.contains("q0"), "{e}");
        let not_unit = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(2.0, 0.0, 0.0, 0.0));
        assert!(d.set_goal(&not_unit).is_err());
        assert!(d.step(0.0).is_err() && d.step(f64::NAN).is_err() && d.step(1e6).is_err());
        assert!(d.set_tau_s(-1.0).is_err());
        assert!(d.weights(3).is_empty() && d.weights(0).len() == 10);
        assert!(orientation_forcing_targets(&p, &[UnitQuaternion::identity(); 2], 0.01).is_err());
        // Start equal to goal without motion: zero targets.
        let t = orientation_forcing_targets(&p, &[UnitQuaternion::identity(); 50], 0.01).unwrap();
        assert!(t.f.iter().flatten().all(|f| f.abs() < 1e-12));
    }
}
