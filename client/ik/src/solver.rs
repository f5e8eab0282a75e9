//! The damped-least-squares solver and the streaming derivatives.

use std::time::{Duration, Instant};

use lfd_model::{ArmModel, JointKind};
use nalgebra::{Isometry3, SMatrix, SVector, Vector3, Vector6};

use crate::error::{IkError, IkParamsError, StopReason};
use crate::linalg::{cholesky_solve, rotation_vector};
use crate::params::IkParams;
use lfd_prng::SplitMix64;

/// Largest fraction of `q_rest − q` the posture bias applies in one iteration: a cold start
/// with a large error must not be dominated by self-motion.
const POSTURE_MAX_FRACTION: f64 = 0.25;
/// Levenberg–Marquardt damping multiplier after a rejected step (and divisor after an
/// accepted one, down to 1).
const BOOST_FACTOR: f64 = 4.0;
/// An attempt whose damping multiplier exceeds this is stuck in a local minimum.
const BOOST_MAX: f64 = 1e8;
/// A joint this close to a limit counts as at the limit for the streaming derivatives, rad.
const AT_LIMIT_RAD: f64 = 1e-9;
/// Time step of the central difference in [`IkSolver::joint_acceleration`], s: its
/// truncation error (~h²) and rounding error (~1e-16/h) are both below 1e-9.
const FD_STEP_S: f64 = 1e-5;
/// Sampling range of restarts for joints without limits (continuous joints), rad.
const CONTINUOUS_SAMPLE_RAD: f64 = std::f64::consts::PI;

/// A converged solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution<const N: usize> {
    /// Joint angles within the limits whose end-frame pose matches the target, rad.
    pub q_rad: SVector<f64, N>,
    /// Remaining end-frame position error, m (≤ `tolerance_m`).
    pub position_error_m: f64,
    /// Remaining orientation error (rotation angle), rad (≤ `tolerance_rad` unless
    /// position-only).
    pub orientation_error_rad: f64,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Random restarts used (0 = converged from the seed).
    pub restarts: usize,
}

/// Error of one configuration against the target.
#[derive(Debug, Clone, Copy)]
struct TaskError {
    /// Weighted 6-D error `[p_t − p; w_o · log(R_t Rᵀ)]`.
    e_w: Vector6<f64>,
    /// `‖e_w‖²`, the cost the iterations decrease.
    cost: f64,
    position_m: f64,
    orientation_rad: f64,
}

/// Bookkeeping across the attempts of one solve.
#[derive(Debug, Clone, Copy)]
struct Tally {
    iterations: usize,
    restarts: usize,
    best_cost: f64,
    best_position_m: f64,
    best_orientation_rad: f64,
}

impl Tally {
    fn record(&mut self, e: &TaskError) {
        if e.cost < self.best_cost {
            self.best_cost = e.cost;
            self.best_position_m = e.position_m;
            self.best_orientation_rad = e.orientation_rad;
        }
    }
}

/// How one attempt ended.
enum AttemptEnd<const N: usize> {
    Converged(SVector<f64, N>, TaskError),
    Failed,
    OutOfTime,
}

/// Inverse kinematics of an `N`-joint arm.
///
/// Owns its model and parameters; every method is allocation-free after [`IkSolver::new`].
#[derive(Debug, Clone)]
pub struct IkSolver<const N: usize> {
    model: ArmModel<N>,
    params: IkParams<N>,
    lower_rad: SVector<f64, N>,
    upper_rad: SVector<f64, N>,
    sample_lower_rad: SVector<f64, N>,
    sample_upper_rad: SVector<f64, N>,
    q_rest_rad: SVector<f64, N>,
    rng: SplitMix64,
}

impl<const N: usize> IkSolver<N> {
    /// A solver for `model` (clone the model if the caller keeps one). Validates `params`,
    /// including that `q_rest_rad` lies within the joint limits.
    pub fn new(model: ArmModel<N>, params: IkParams<N>) -> Result<Self, IkParamsError> {
        params.validate()?;
        let mut lower_rad = SVector::<f64, N>::zeros();
        let mut upper_rad = SVector::<f64, N>::zeros();
        let mut sample_lower_rad = SVector::<f64, N>::zeros();
        let mut sample_upper_rad = SVector::<f64, N>::zeros();
        for (i, j) in model.joints().iter().enumerate() {
            let unlimited = j.kind == JointKind::Continuous
                || !(j.lower_rad.is_finite() && j.upper_rad.is_finite());
            lower_rad[i] = if unlimited {
                f64::NEG_INFINITY
            } else {
                j.lower_rad
            };
            upper_rad[i] = if unlimited {
                f64::INFINITY
            } else {
                j.upper_rad
            };
            sample_lower_rad[i] = if unlimited {
                -CONTINUOUS_SAMPLE_RAD
            } else {
                j.lower_rad
            };
            sample_upper_rad[i] = if unlimited {
                CONTINUOUS_SAMPLE_RAD
            } else {
                j.upper_rad
            };
        }
        let mid_rad = (sample_lower_rad + sample_upper_rad) * 0.5;
        let q_rest_rad = params.q_rest_rad.unwrap_or(mid_rad);
        for i in 0..N {
            if !(lower_rad[i] <= q_rest_rad[i] && q_rest_rad[i] <= upper_rad[i]) {
                return Err(IkParamsError {
                    field: "q_rest_rad",
                    joint: Some(i),
                    value: q_rest_rad[i],
                    allowed: "within the joint's URDF limits",
                });
            }
        }
        Ok(Self {
            rng: SplitMix64::new(params.seed),
            model,
            params,
            lower_rad,
            upper_rad,
            sample_lower_rad,
            sample_upper_rad,
            q_rest_rad,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &IkParams<N> {
        &self.params
    }

    /// Replaces the parameters (validated as in [`IkSolver::new`]); restarts the PRNG from
    /// the new seed. Clones the model, so it allocates: a set-up call, not for the loop.
    pub fn set_params(&mut self, params: IkParams<N>) -> Result<(), IkParamsError> {
        let next = Self::new(self.model.clone(), params)?;
        *self = next;
        Ok(())
    }

    /// The arm model.
    pub fn model(&self) -> &ArmModel<N> {
        &self.model
    }

    /// Lower joint limits, rad (−∞ for continuous joints).
    pub fn lower_rad(&self) -> &SVector<f64, N> {
        &self.lower_rad
    }

    /// Upper joint limits, rad (+∞ for continuous joints).
    pub fn upper_rad(&self) -> &SVector<f64, N> {
        &self.upper_rad
    }

    /// The middle of each joint's range (0 for continuous joints): TRAC-IK's benchmark seed.
    pub fn mid_range_rad(&self) -> SVector<f64, N> {
        (self.sample_lower_rad + self.sample_upper_rad) * 0.5
    }

    /// The comfortable posture of the null-space bias.
    pub fn q_rest_rad(&self) -> &SVector<f64, N> {
        &self.q_rest_rad
    }

    /// Restarts the restart PRNG from `params.seed`, so the next solves repeat exactly.
    pub fn reset_rng(&mut self) {
        self.rng = SplitMix64::new(self.params.seed);
    }

    /// A uniformly random configuration within the limits (±π for continuous joints), drawn
    /// from `rng`.
    pub fn random_configuration(&self, rng: &mut SplitMix64) -> SVector<f64, N> {
        SVector::from_fn(|i, _| rng.uniform(self.sample_lower_rad[i], self.sample_upper_rad[i]))
    }

    /// `q` clamped into the joint limits.
    pub fn clamp_to_limits(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::from_fn(|i, _| q[i].clamp(self.lower_rad[i], self.upper_rad[i]))
    }

    /// Solves for a configuration whose end-frame pose is `target` (root frame): first
    /// from `q_seed` (clamped into the limits), then from up to `max_restarts` random
    /// configurations, within `time_budget_s` (which bounds the restarts; the attempt from the
    /// seed always finishes).
    pub fn solve(
        &mut self,
        target: &Isometry3<f64>,
        q_seed: &SVector<f64, N>,
    ) -> Result<IkSolution<N>, IkError> {
        self.solve_with_restarts(target, q_seed, self.params.max_restarts)
    }

    /// [`IkSolver::solve`] from the seed only, whatever `max_restarts` says: for streaming,
    /// where a restart could land on another arm configuration and make the setpoint jump.
    pub fn solve_warm(
        &mut self,
        target: &Isometry3<f64>,
        q_seed: &SVector<f64, N>,
    ) -> Result<IkSolution<N>, IkError> {
        self.solve_with_restarts(target, q_seed, 0)
    }

    /// Whether `target` is reachable within the limits and tolerances (a full
    /// [`IkSolver::solve`] with restarts): the goal check.
    pub fn reachable_with(&mut self, target: &Isometry3<f64>, q_seed: &SVector<f64, N>) -> bool {
        self.solve(target, q_seed).is_ok()
    }

    fn solve_with_restarts(
        &mut self,
        target: &Isometry3<f64>,
        q_seed: &SVector<f64, N>,
        restarts: usize,
    ) -> Result<IkSolution<N>, IkError> {
        let start = Instant::now();
        if target.translation.vector.iter().any(|v| !v.is_finite()) {
            return Err(IkError::NonFiniteTarget {
                part: "translation",
            });
        }
        let quat = target.rotation.quaternion();
        if quat.coords.iter().any(|v| !v.is_finite()) || (quat.norm() - 1.0).abs() > 1e-6 {
            return Err(IkError::NonFiniteTarget { part: "rotation" });
        }
        if let Some((joint, value)) = q_seed.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IkError::NonFiniteSeed {
                joint,
                value: *value,
            });
        }
        // A budget too large for a Duration means no budget.
        let deadline = Duration::try_from_secs_f64(self.params.time_budget_s)
            .ok()
            .and_then(|d| start.checked_add(d));
        let mut tally = Tally {
            iterations: 0,
            restarts: 0,
            best_cost: f64::INFINITY,
            best_position_m: f64::INFINITY,
            best_orientation_rad: f64::INFINITY,
        };
        let mut q0 = *q_seed;
        for attempt in 0..=restarts {
            if attempt > 0 {
                tally.restarts += 1;
                let mut rng = self.rng;
                q0 = self.random_configuration(&mut rng);
                self.rng = rng;
            }
            // The attempt from the seed (bounded by `max_iterations`) always runs to its end:
            // a preemption of the calling thread must not refuse a goal the seed reaches.
            let attempt_deadline = if attempt == 0 { None } else { deadline };
            match self.attempt(target, &q0, attempt_deadline, &mut tally) {
                AttemptEnd::Converged(q_rad, e) => {
                    return Ok(IkSolution {
                        q_rad,
                        position_error_m: e.position_m,
                        orientation_error_rad: e.orientation_rad,
                        iterations: tally.iterations,
                        restarts: tally.restarts,
                    });
                }
                AttemptEnd::OutOfTime => {
                    return Err(self.unreachable(&tally, StopReason::TimeBudget));
                }
                AttemptEnd::Failed => {}
            }
        }
        Err(self.unreachable(&tally, StopReason::AttemptsExhausted))
    }

    fn unreachable(&self, t: &Tally, stopped_by: StopReason) -> IkError {
        IkError::Unreachable {
            position_error_m: t.best_position_m,
            orientation_error_rad: t.best_orientation_rad,
            tolerance_m: self.params.tolerance_m,
            tolerance_rad: self.params.tolerance_rad,
            iterations: t.iterations,
            restarts: t.restarts,
            stopped_by,
        }
    }

    /// One Levenberg–Marquardt descent from `q_start`.
    fn attempt(
        &self,
        target: &Isometry3<f64>,
        q_start: &SVector<f64, N>,
        deadline: Option<Instant>,
        tally: &mut Tally,
    ) -> AttemptEnd<N> {
        let p = &self.params;
        let lambda_min2 = p.damping_min_m * p.damping_min_m;
        let mut q = self.clamp_to_limits(q_start);
        let (pose, jac) = self.model.fk_jacobian(&q);
        let mut jw = self.weight_rows(jac);
        let mut err = self.task_error(target, &pose);
        tally.record(&err);
        if self.converged(&err) {
            return AttemptEnd::Converged(q, err);
        }
        let mut boost = 1.0;
        let mut checkpoint_cost = err.cost;
        let mut since_checkpoint = 0;
        for _ in 0..p.max_iterations {
            if deadline.is_some_and(|d| Instant::now() >= d) {
                return AttemptEnd::OutOfTime;
            }
            tally.iterations += 1;
            let lambda2 = boost * (lambda_min2 + p.damping_error_gain * err.cost);
            // Posture bias, scaled with the error so it vanishes at convergence (the
            // Gauss–Newton steps keep their fast final rate) and equals the velocity form
            // k·‖ẋ‖·(q_rest − q) of `joint_velocity` when streaming.
            let fraction = (p.posture_gain_per_m * err.cost.sqrt()).min(POSTURE_MAX_FRACTION);
            let mut d = (self.q_rest_rad - q).component_mul(&p.posture_weights) * fraction;
            let mut free = [true; N];
            let Some(mut dq) = self.projected_solve(&jw, &free, &err.e_w, &d, lambda2) else {
                return AttemptEnd::Failed;
            };
            // Joints the step would push past a limit move onto it and are held there; the
            // others re-solve for the rest of the error (a projected step, rather than a
            // clamp that would bend the step direction).
            let mut clipped = false;
            for i in 0..N {
                let next = q[i] + dq[i];
                if next > self.upper_rad[i] {
                    d[i] = self.upper_rad[i] - q[i];
                    free[i] = false;
                    clipped = true;
                } else if next < self.lower_rad[i] {
                    d[i] = self.lower_rad[i] - q[i];
                    free[i] = false;
                    clipped = true;
                }
            }
            if clipped && let Some(dq2) = self.projected_solve(&jw, &free, &err.e_w, &d, lambda2) {
                dq = dq2;
            }
            let longest = dq.amax();
            if longest > p.max_step_rad {
                dq *= p.max_step_rad / longest;
            }
            let q_next = self.clamp_to_limits(&(q + dq));
            let (pose_next, jac_next) = self.model.fk_jacobian(&q_next);
            let err_next = self.task_error(target, &pose_next);
            if err_next.cost < err.cost {
                q = q_next;
                jw = self.weight_rows(jac_next);
                err = err_next;
                boost = (boost / BOOST_FACTOR).max(1.0);
                tally.record(&err);
                if self.converged(&err) {
                    return AttemptEnd::Converged(q, err);
                }
            } else {
                boost *= BOOST_FACTOR;
                if boost > BOOST_MAX || err_next.cost.is_nan() {
                    return AttemptEnd::Failed;
                }
            }
            since_checkpoint += 1;
            if since_checkpoint >= p.stall_iterations {
                if err.cost > checkpoint_cost * (1.0 - p.stall_fraction) {
                    return AttemptEnd::Failed;
                }
                checkpoint_cost = err.cost;
                since_checkpoint = 0;
            }
        }
        AttemptEnd::Failed
    }

    fn converged(&self, e: &TaskError) -> bool {
        e.position_m <= self.params.tolerance_m
            && (self.position_only() || e.orientation_rad <= self.params.tolerance_rad)
    }

    fn position_only(&self) -> bool {
        self.params.orientation_weight_m_per_rad == 0.0
    }

    /// Pose error of `pose` against `target`: position difference and the rotation vector
    /// `log(R_t Rᵀ)`, both in root-frame axes like the Jacobian's rows.
    fn task_error(&self, target: &Isometry3<f64>, pose: &Isometry3<f64>) -> TaskError {
        let ep: Vector3<f64> = target.translation.vector - pose.translation.vector;
        let er = rotation_vector(&(target.rotation * pose.rotation.inverse()));
        let w = self.params.orientation_weight_m_per_rad;
        let e_w = Vector6::new(ep.x, ep.y, ep.z, w * er.x, w * er.y, w * er.z);
        TaskError {
            e_w,
            cost: e_w.norm_squared(),
            position_m: ep.norm(),
            orientation_rad: er.norm(),
        }
    }

    /// The Jacobian with its angular rows scaled by the orientation weight.
    fn weight_rows(&self, mut jac: SMatrix<f64, 6, N>) -> SMatrix<f64, 6, N> {
        jac.fixed_rows_mut::<3>(3)
            .scale_mut(self.params.orientation_weight_m_per_rad);
        jac
    }

    /// A task vector `[v; ω]` with its angular part scaled by the orientation weight.
    fn weight_task(&self, x: &Vector6<f64>) -> Vector6<f64> {
        let w = self.params.orientation_weight_m_per_rad;
        Vector6::new(x[0], x[1], x[2], w * x[3], w * x[4], w * x[5])
    }

    /// `Δ = d + Jfᵀ (Jf Jfᵀ + λ² I)⁻¹ (r − Jw d)`, where `Jf` is `Jw` with the columns of the
    /// joints not `free` zeroed: those joints move by exactly `d_i`, the free ones by `d_i`
    /// plus the damped least-squares correction of what remains of `r`. For free joints,
    /// `d` is thus projected into the (damped) null space.
    fn projected_solve(
        &self,
        jw: &SMatrix<f64, 6, N>,
        free: &[bool; N],
        r: &Vector6<f64>,
        d: &SVector<f64, N>,
        lambda2: f64,
    ) -> Option<SVector<f64, N>> {
        let jf = Self::free_columns(jw, free);
        let a = self.task_matrix(&jf, lambda2);
        let (y, _) = cholesky_solve(&a, &(r - jw * d))?;
        Some(d + jf.transpose() * y)
    }

    fn free_columns(jw: &SMatrix<f64, 6, N>, free: &[bool; N]) -> SMatrix<f64, 6, N> {
        let mut jf = *jw;
        for i in 0..N {
            if !free[i] {
                jf.column_mut(i).fill(0.0);
            }
        }
        jf
    }

    /// `Jf Jfᵀ + λ² I`; in position-only mode the (zero) angular block gets the identity so
    /// the system stays definite and those rows solve to 0.
    fn task_matrix(&self, jf: &SMatrix<f64, 6, N>, lambda2: f64) -> SMatrix<f64, 6, 6> {
        // Lower triangle only, mirrored: half the multiplications of the generic product.
        let mut a = SMatrix::<f64, 6, 6>::zeros();
        for r in 0..6 {
            for c in 0..=r {
                let mut s = 0.0;
                for i in 0..N {
                    s += jf[(r, i)] * jf[(c, i)];
                }
                a[(r, c)] = s;
                a[(c, r)] = s;
            }
        }
        let pad = if self.position_only() { 1.0 } else { 0.0 };
        for k in 0..6 {
            a[(k, k)] += lambda2 + if k >= 3 { pad } else { 0.0 };
        }
        a
    }

    /// The streaming pseudo-inverse: `d + J⁺(r − J d)` with `J⁺ = Jᵀ(J Jᵀ + λ² I)⁻¹` undamped
    /// away from singularities and Nakamura–Hanafusa damping
    /// `λ² = λ_s² (1 − w/w₀)²` when the manipulability `w = √det(J Jᵀ)` drops below `w₀`.
    /// Joints at a limit whose result would push further out are held (their rate is `0`)
    /// and the rest re-solved. Non-finite input gives a non-finite result.
    fn streaming_solve(
        &self,
        q: &SVector<f64, N>,
        jw: &SMatrix<f64, 6, N>,
        r: &Vector6<f64>,
        d: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let mut free = [true; N];
        let mut dd = *d;
        let out = self.damped_solve(jw, &free, r, &dd);
        let mut held = false;
        for i in 0..N {
            let at_upper = q[i] >= self.upper_rad[i] - AT_LIMIT_RAD && out[i] > 0.0;
            let at_lower = q[i] <= self.lower_rad[i] + AT_LIMIT_RAD && out[i] < 0.0;
            if at_upper || at_lower {
                free[i] = false;
                dd[i] = 0.0;
                held = true;
            }
        }
        if held {
            self.damped_solve(jw, &free, r, &dd)
        } else {
            out
        }
    }

    fn damped_solve(
        &self,
        jw: &SMatrix<f64, 6, N>,
        free: &[bool; N],
        r: &Vector6<f64>,
        d: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let p = &self.params;
        let jf = Self::free_columns(jw, free);
        let rhs = r - jw * d;
        let manipulability = match cholesky_solve(&self.task_matrix(&jf, 0.0), &rhs) {
            Some((y, w)) if w >= p.singular_manipulability => return d + jf.transpose() * y,
            Some((_, w)) => w,
            None => 0.0,
        };
        let ratio = 1.0 - manipulability / p.singular_manipulability;
        // A floor keeps the system definite when λ_s = 0 was configured.
        let lambda2 = (p.singular_damping_m * ratio).powi(2).max(1e-12);
        match cholesky_solve(&self.task_matrix(&jf, lambda2), &rhs) {
            Some((y, _)) => d + jf.transpose() * y,
            None => SVector::from_element(f64::NAN),
        }
    }

    /// The posture rate `k · s · W (q_rest − q)` for a weighted task speed `s`.
    fn posture_rate(&self, q: &SVector<f64, N>, speed: f64) -> SVector<f64, N> {
        (self.q_rest_rad - q).component_mul(&self.params.posture_weights)
            * (self.params.posture_gain_per_m * speed)
    }

    /// `q̇ = J⁺ ẋ + (I − J⁺J) k‖ẋ‖ W (q_rest − q)` for the weighted task velocity.
    fn velocity_weighted(&self, q: &SVector<f64, N>, xdot_w: &Vector6<f64>) -> SVector<f64, N> {
        let jw = self.weight_rows(self.model.jacobian(q));
        let d = self.posture_rate(q, xdot_w.norm());
        self.streaming_solve(q, &jw, xdot_w, &d)
    }

    /// Joint velocity for the end-frame twist `xdot = [v; ω]` (m/s, rad/s, root frame):
    /// `q̇_d = J⁺[ẋ; ω]` plus the null-space posture term `(I − J⁺J) k‖ẋ‖ W (q_rest − q)`,
    /// the velocity form of the bias [`IkSolver::solve`] applies, so streamed `q_d` and
    /// `q̇_d` agree. `J q̇ = ẋ` holds exactly away from singularities (damped near them) and
    /// unless a joint at a limit is held. In position-only mode `ω` is ignored.
    pub fn joint_velocity(&self, q: &SVector<f64, N>, xdot: &Vector6<f64>) -> SVector<f64, N> {
        self.velocity_weighted(q, &self.weight_task(xdot))
    }

    /// Joint acceleration for the end-frame acceleration `xddot = [ẍ; ω̇]` given the joint
    /// velocity `qdot` (from [`IkSolver::joint_velocity`]):
    /// `q̈_d = J⁺([ẍ; ω̇] − J̇q̇) + (I − J⁺J) a_n`, where the null-space part `a_n` is the
    /// time derivative of [`IkSolver::joint_velocity`] along (q̇, ẍ) (central difference),
    /// so that `q̈_d` is the derivative of the streamed `q̇_d` and not only task-consistent.
    pub fn joint_acceleration(
        &self,
        q: &SVector<f64, N>,
        qdot: &SVector<f64, N>,
        xddot: &Vector6<f64>,
    ) -> SVector<f64, N> {
        let jw = self.weight_rows(self.model.jacobian(q));
        let xdot_w = jw * qdot;
        let xddot_w = self.weight_task(xddot);
        let h = FD_STEP_S;
        let v_plus = self.velocity_weighted(&(q + qdot * h), &(xdot_w + xddot_w * h));
        let v_minus = self.velocity_weighted(&(q - qdot * h), &(xdot_w - xddot_w * h));
        let a_n = (v_plus - v_minus) / (2.0 * h);
        let r = xddot_w - self.weight_task(&self.model.jdot_qdot(q, qdot));
        self.streaming_solve(q, &jw, &r, &a_n)
    }
}
