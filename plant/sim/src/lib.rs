//! The plant simulation of a serial arm with `N` joints (any URDF arm `lfd-model` loads):
//! eq. 22 plus the dynamics the controller is not told about, integrated with sub-steps; no
//! IPC.
//!
//! # Model
//!
//! The true plant is the URDF model (`lfd-model`) perturbed by [`PlantParams`]: a payload at
//! the end frame, per-body mass scale and centre-of-mass offset. Every per-joint default is
//! derived from the model ([`PlantParams::for_arm`]). It moves by
//!
//! ```text
//! M(q) q̈ + C(q, q̇) q̇ + G(q) = sat(τ) + τ_d(t) − D q̇ − F_c tanh(q̇/ε) + τ_stop(q, q̇)
//! ```
//!
//! which is eq. 22 with: `sat` the clip at the model's effort limits;
//! `τ_d` a bounded sum of sinusoids ([`Disturbance`]); `D` the URDF joint damping plus extra
//! viscous friction; smooth Coulomb friction of level `F_c` and velocity scale ε; and stiff
//! one-sided spring-damper stops at the joint position limits (force only pushes the joint
//! back inside; damping critical relative to the joint's own inertia `M_ii(q)`).
//!
//! # Integrator: linearly implicit Euler with sub-steps
//!
//! The stiff parts are all joint-local. On Baxter's wrist (smallest mass-matrix eigenvalue
//! ~0.0035 kg·m²) they are: the damping (`D/M_ii` ≈ 210 s⁻¹), the Coulomb slope near zero
//! velocity (`F_c/(ε M_ii)` ≈ 8600 s⁻¹ with the defaults) and the stops (`sqrt(k/M_ii)` ≈
//! 1200 rad/s, damping ≈ 2400 s⁻¹); lighter distal bodies make them stiffer still.
//! Explicit schemes (explicit/semi-implicit Euler, RK4) would need steps below ~0.1–0.2 ms
//! for these; RK4 at 1 ms is unstable on them. Instead each sub-step of length h linearises
//! the velocity- and position-dependent joint torques around the current state and solves
//!
//! ```text
//! (M(q) + h·(B + C_s) + h²·K_s) Δq̇ = h·(f(q, q̇) − h·K_s q̇),   q̇ ← q̇ + Δq̇,   q ← q + h·q̇
//! ```
//!
//! with `f` the full right-hand side minus the bias `C q̇ + G`, `B = D + F_c/ε·sech²(q̇/ε)`
//! the friction slope and `K_s`, `C_s` the active stops' stiffness and damping (all
//! diagonal). This is unconditionally stable for the dissipative and stop terms (the matrix is
//! symmetric positive definite, solved by Cholesky); the rigid-body coupling terms are
//! smooth on the scale of a millisecond. Stability therefore does not depend on the number
//! of sub-steps (`PlantParams::substeps`, default 2); accuracy does, to first order (see
//! that field). `M(q)` and τ_d are evaluated once per step, the bias, friction and stops at
//! every sub-step.
//!
//! For the lockstep round trip, [`Plant::prepare`] computes everything of the next step that
//! does not depend on the torque (M, τ_d, the first sub-step's linearisation and Cholesky
//! factor) while the plant waits for the command; the step that follows is then one
//! triangular solve plus the remaining sub-steps, with bit-identical results. Stepping never
//! allocates.
//!
//! # Brakes
//!
//! [`Plant::set_brake`] models the joint brakes (engaged when the arm is disabled or its
//! commands stop): an ideal lock — position held where it was engaged, velocity zero,
//! motor torque off. Simulated time still advances. Releasing resumes from rest.

pub mod config;
mod disturbance;
mod params;

pub use config::PlantSection;
pub use disturbance::Disturbance;
pub use params::{DISTURBANCE_COMPONENTS, DisturbanceParams, ParamError, PlantParams};

use core::fmt;
use std::path::Path;

use lfd_model::{ArmModel, ArmSpec, ModelError};
use nalgebra::{Cholesky, Const, Matrix3, SMatrix, SVector, Vector3};

/// One value per joint.
pub type JointVector<const N: usize> = SVector<f64, N>;

/// Longest accepted [`Plant::step`], s.
pub const MAX_STEP_S: f64 = 0.1;

/// Conditions reported with the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SimFlags {
    /// The brakes are engaged.
    pub braking: bool,
    /// At least one joint is beyond a position limit (in its stop).
    pub at_position_limit: bool,
    /// At least one joint torque of the last step was clipped at its effort limit.
    pub torque_saturated: bool,
}

/// Construction failures.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// A parameter is out of range.
    Param(ParamError),
    /// Loading or perturbing the model failed.
    Model(ModelError),
    /// A joint position given as initial or reset state lies outside the joint's limits.
    OutsideLimits {
        /// Which input: `plant.initial_q_rad` or `reset.q_rad`.
        field: &'static str,
        /// Joint index.
        joint: usize,
        /// The value, rad.
        value_rad: f64,
        /// Lower limit, rad.
        lower_rad: f64,
        /// Upper limit, rad.
        upper_rad: f64,
    },
    /// A state value given to [`Plant::set_state`] is NaN or infinite.
    NonFiniteState {
        /// Joint index.
        joint: usize,
    },
    /// The model's effort limit of a joint is not a finite torque > 0 (a URDF `<limit>`
    /// without `effort`, say): the joint could not be actuated.
    EffortLimit {
        /// Joint index.
        joint: usize,
        /// URDF joint name.
        name: String,
        /// The limit, N·m.
        effort_nm: f64,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Param(e) => write!(f, "{e}"),
            SimError::Model(e) => write!(f, "plant model: {e}"),
            SimError::OutsideLimits {
                field,
                joint,
                value_rad,
                lower_rad,
                upper_rad,
            } => write!(
                f,
                "{field}[{joint}] = {value_rad} rad is outside the joint's limits \
                 [{lower_rad}, {upper_rad}]"
            ),
            SimError::NonFiniteState { joint } => {
                write!(f, "state of joint {joint} is not finite")
            }
            SimError::EffortLimit {
                joint,
                name,
                effort_nm,
            } => write!(
                f,
                "joint {joint} ({name}) has effort limit {effort_nm} N·m: a finite torque > 0 \
                 is needed (override it with ArmModel::set_effort_limit)"
            ),
        }
    }
}

impl std::error::Error for SimError {}

impl From<ParamError> for SimError {
    fn from(e: ParamError) -> Self {
        SimError::Param(e)
    }
}

impl From<ModelError> for SimError {
    fn from(e: ModelError) -> Self {
        SimError::Model(e)
    }
}

/// A refused step; the state is unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepError {
    /// The commanded torque of this joint is NaN or infinite.
    NonFiniteTorque {
        /// Joint index.
        joint: usize,
    },
    /// `dt_s` is not finite or not in (0, [`MAX_STEP_S`]].
    InvalidDt {
        /// The refused step length.
        dt_s: f64,
    },
    /// The integration produced a non-finite state (never seen with valid parameters).
    Diverged,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StepError::NonFiniteTorque { joint } => {
                write!(f, "commanded torque of joint {joint} is not finite")
            }
            StepError::InvalidDt { dt_s } => {
                write!(f, "step of {dt_s} s refused: allowed (0, {MAX_STEP_S}] s")
            }
            StepError::Diverged => write!(f, "integration diverged; step refused"),
        }
    }
}

impl std::error::Error for StepError {}

/// The simulated arm with `N` joints (1 ≤ `N`; every type is fixed-size, so nothing
/// allocates after [`Plant::new`]).
#[derive(Debug, Clone)]
pub struct Plant<const N: usize> {
    /// The true plant: URDF model with payload, mass and COM errors applied.
    model: ArmModel<N>,
    params: PlantParams<N>,
    damping_nms_per_rad: [f64; N],
    coulomb_nm: [f64; N],
    effort_nm: [f64; N],
    lower_rad: [f64; N],
    upper_rad: [f64; N],
    disturbance: Disturbance<N>,
    q: JointVector<N>,
    qdot: JointVector<N>,
    tau_applied: JointVector<N>,
    tau_disturbance: JointVector<N>,
    brake_q: JointVector<N>,
    sim_time_ns: u64,
    flags: SimFlags,
    prepared: Option<FirstSubstep<N>>,
}

/// One sub-step's torque-independent linearisation.
#[derive(Debug, Clone)]
struct Linearization<const N: usize> {
    chol: Cholesky<f64, Const<N>>,
    g: JointVector<N>,
    stiff_v: JointVector<N>,
}

/// What [`Plant::prepare`] computes ahead of a step, with the state it is valid for.
#[derive(Debug, Clone)]
struct FirstSubstep<const N: usize> {
    q: JointVector<N>,
    qdot: JointVector<N>,
    sim_time_ns: u64,
    dt_bits: u64,
    h: f64,
    tau_d: JointVector<N>,
    m: SMatrix<f64, N, N>,
    lin: Linearization<N>,
}

impl<const N: usize> FirstSubstep<N> {
    fn is_for(
        &self,
        q: &JointVector<N>,
        qdot: &JointVector<N>,
        sim_time_ns: u64,
        dt_s: f64,
    ) -> bool {
        let same = |a: &JointVector<N>, b: &JointVector<N>| {
            a.iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits())
        };
        self.sim_time_ns == sim_time_ns
            && self.dt_bits == dt_s.to_bits()
            && same(&self.q, q)
            && same(&self.qdot, qdot)
    }
}

impl<const N: usize> Plant<N> {
    /// Builds the true plant from the nominal (URDF) model and `params`, at rest at
    /// `params.initial_q_rad`, brakes released. The payload is merged into the last moving
    /// body; the effort limits are the model's.
    pub fn new(nominal: &ArmModel<N>, params: &PlantParams<N>) -> Result<Self, SimError> {
        const { assert!(N >= 1, "a plant needs at least one joint") };
        params.validate()?;
        for (joint, info) in nominal.joints().iter().enumerate() {
            if !(info.effort_nm.is_finite() && info.effort_nm > 0.0) {
                return Err(SimError::EffortLimit {
                    joint,
                    name: info.name.clone(),
                    effort_nm: info.effort_nm,
                });
            }
        }
        let mut model = nominal.clone();
        for i in 0..N {
            model.scale_body_mass(i, params.mass_scale[i])?;
            model.offset_body_com(i, Vector3::from(params.com_offset_m[i]))?;
        }
        // After the body errors, so the payload keeps exactly its given mass and inertia.
        let [ix, iy, iz] = params.payload_inertia_kgm2;
        model.add_payload(
            params.payload_mass_kg,
            Vector3::from(params.payload_com_m),
            Matrix3::from_diagonal(&Vector3::new(ix, iy, iz)),
        )?;
        let joints = nominal.joints();
        let mut plant = Self {
            damping_nms_per_rad: core::array::from_fn(|i| {
                let urdf = if params.use_urdf_damping {
                    joints[i].damping_nms_per_rad
                } else {
                    0.0
                };
                urdf + params.viscous_friction_nms_per_rad[i]
            }),
            coulomb_nm: params.coulomb_friction_nm,
            effort_nm: core::array::from_fn(|i| joints[i].effort_nm),
            lower_rad: core::array::from_fn(|i| joints[i].lower_rad),
            upper_rad: core::array::from_fn(|i| joints[i].upper_rad),
            disturbance: Disturbance::new(&params.disturbance),
            model,
            params: *params,
            q: JointVector::zeros(),
            qdot: JointVector::zeros(),
            tau_applied: JointVector::zeros(),
            tau_disturbance: JointVector::zeros(),
            brake_q: JointVector::zeros(),
            sim_time_ns: 0,
            flags: SimFlags::default(),
            prepared: None,
        };
        plant.check_within_limits("plant.initial_q_rad", &params.initial_q_rad)?;
        plant.q = JointVector::from(params.initial_q_rad);
        plant.brake_q = plant.q;
        Ok(plant)
    }

    /// Loads the nominal model from a URDF and builds the plant.
    pub fn from_urdf_file(
        path: &Path,
        spec: &ArmSpec,
        params: &PlantParams<N>,
    ) -> Result<Self, SimError> {
        let nominal = ArmModel::<N>::from_urdf_file(path, spec)?;
        Self::new(&nominal, params)
    }

    fn check_within_limits(&self, field: &'static str, q: &[f64; N]) -> Result<(), SimError> {
        for (i, &value_rad) in q.iter().enumerate() {
            let (lo, hi) = (self.lower_rad[i], self.upper_rad[i]);
            if !(value_rad.is_finite() && value_rad >= lo && value_rad <= hi) {
                return Err(SimError::OutsideLimits {
                    field,
                    joint: i,
                    value_rad,
                    lower_rad: lo,
                    upper_rad: hi,
                });
            }
        }
        Ok(())
    }

    /// Puts the arm at rest at `q_rad` (inside the limits), time 0, brakes as they were
    /// (engaged brakes now hold `q_rad`).
    pub fn reset(&mut self, q_rad: &JointVector<N>) -> Result<(), SimError> {
        self.check_within_limits("reset.q_rad", &(*q_rad).into())?;
        self.prepared = None;
        self.q = *q_rad;
        self.qdot = JointVector::zeros();
        self.brake_q = *q_rad;
        self.tau_applied = JointVector::zeros();
        self.tau_disturbance = JointVector::zeros();
        self.sim_time_ns = 0;
        self.flags.at_position_limit = false;
        self.flags.torque_saturated = false;
        Ok(())
    }

    /// Sets position and velocity (e.g. to start a test in motion or inside a stop).
    pub fn set_state(
        &mut self,
        q_rad: &JointVector<N>,
        qdot_rad_s: &JointVector<N>,
    ) -> Result<(), SimError> {
        for i in 0..N {
            if !(q_rad[i].is_finite() && qdot_rad_s[i].is_finite()) {
                return Err(SimError::NonFiniteState { joint: i });
            }
        }
        self.prepared = None;
        self.q = *q_rad;
        self.qdot = *qdot_rad_s;
        self.brake_q = *q_rad;
        self.flags.at_position_limit = self.outside_limits();
        Ok(())
    }

    /// Engages (holding the current position, velocity to zero) or releases the brakes.
    pub fn set_brake(&mut self, engaged: bool) {
        if engaged && !self.flags.braking {
            self.brake_q = self.q;
            self.qdot = JointVector::zeros();
            self.tau_applied = JointVector::zeros();
        }
        self.flags.braking = engaged;
    }

    /// Advances by `dt_s` with the commanded torque held constant (zero-order hold),
    /// in `params.substeps` linearly implicit sub-steps. Allocation-free. On error the state
    /// is unchanged.
    pub fn step(&mut self, tau_cmd_nm: &JointVector<N>, dt_s: f64) -> Result<(), StepError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_STEP_S) {
            return Err(StepError::InvalidDt { dt_s });
        }
        for joint in 0..N {
            if !tau_cmd_nm[joint].is_finite() {
                return Err(StepError::NonFiniteTorque { joint });
            }
        }
        let t0_s = self.sim_time_s();
        let dt_ns = (dt_s * 1e9).round() as u64;
        if self.flags.braking {
            self.q = self.brake_q;
            self.qdot = JointVector::zeros();
            self.tau_applied = JointVector::zeros();
            self.tau_disturbance = JointVector::from(self.disturbance.torque_nm(t0_s + 0.5 * dt_s));
            self.flags.torque_saturated = false;
            self.sim_time_ns += dt_ns;
            self.flags.at_position_limit = self.outside_limits();
            return Ok(());
        }

        // Saturation at the effort limits.
        let mut saturated = false;
        let mut tau = JointVector::zeros();
        for i in 0..N {
            let e = self.effort_nm[i];
            tau[i] = tau_cmd_nm[i].clamp(-e, e);
            saturated |= tau[i] != tau_cmd_nm[i];
        }

        let (q0, v0) = (self.q, self.qdot);
        // The first sub-step's linearisation depends on the state only, not on the torque:
        // `prepare` may have computed it while the plant waited for the command.
        let first = match self.prepared.take() {
            Some(p) if p.is_for(&self.q, &self.qdot, self.sim_time_ns, dt_s) => p,
            _ => self.linearize_first(dt_s)?,
        };
        let tau_ext = tau + first.tau_d;
        self.apply(&first.lin, &tau_ext, first.h);
        for _ in 1..self.params.substeps {
            let lin = match self.linearize(&first.m, first.h) {
                Ok(lin) => lin,
                Err(e) => {
                    self.q = q0;
                    self.qdot = v0;
                    return Err(e);
                }
            };
            self.apply(&lin, &tau_ext, first.h);
        }
        if self
            .q
            .iter()
            .chain(self.qdot.iter())
            .any(|x| !x.is_finite())
        {
            self.q = q0;
            self.qdot = v0;
            return Err(StepError::Diverged);
        }
        self.tau_applied = tau;
        self.tau_disturbance = first.tau_d;
        self.sim_time_ns += dt_ns;
        self.flags.torque_saturated = saturated;
        self.flags.at_position_limit = self.outside_limits();
        Ok(())
    }

    /// Precomputes the torque-independent part of the next [`Plant::step`] of length `dt_s`
    /// (mass matrix, disturbance, the first sub-step's linearisation and its Cholesky
    /// factor), so that the step after the command arrives is cheaper. The next `step` uses
    /// it if the state, time and `dt_s` are unchanged, with bit-identical results either
    /// way. Allocation-free; a no-op while braked or for an invalid `dt_s`.
    pub fn prepare(&mut self, dt_s: f64) {
        self.prepared = None;
        if self.flags.braking || !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= MAX_STEP_S) {
            return;
        }
        self.prepared = self.linearize_first(dt_s).ok();
    }

    /// Whether a [`Plant::prepare`]d linearisation is ready for the next step of `dt_s`.
    pub fn is_prepared_for(&self, dt_s: f64) -> bool {
        self.prepared
            .as_ref()
            .is_some_and(|p| p.is_for(&self.q, &self.qdot, self.sim_time_ns, dt_s))
    }

    /// Once per step: M(q) (it changes by O(|q̇|·dt), < 0.5 % in 1 ms at 4 rad/s) and τ_d at
    /// mid-step (≤ 2 Hz by default: it moves < 1.3 % of its bound in 1 ms); then the first
    /// sub-step's linearisation. The state-dependent bias, friction and stop torques are
    /// linearised again at every sub-step.
    fn linearize_first(&self, dt_s: f64) -> Result<FirstSubstep<N>, StepError> {
        let h = dt_s / f64::from(self.params.substeps);
        let m = self.model.mass_matrix(&self.q);
        let lin = self.linearize(&m, h)?;
        Ok(FirstSubstep {
            q: self.q,
            qdot: self.qdot,
            sim_time_ns: self.sim_time_ns,
            dt_bits: dt_s.to_bits(),
            h,
            tau_d: JointVector::from(self.disturbance.torque_nm(self.sim_time_s() + 0.5 * dt_s)),
            m,
            lin,
        })
    }

    /// Linearises the torque-independent right-hand side around the current state for one
    /// linearly implicit Euler sub-step of length `h` (see the crate docs): factorises
    /// `M + h·(B + C_s) + h²·K_s` and collects `g = −(C q̇ + G) − friction + τ_stop` and
    /// `K_s q̇`.
    #[inline]
    fn linearize(&self, m: &SMatrix<f64, N, N>, h: f64) -> Result<Linearization<N>, StepError> {
        let bias = self.model.bias_torque(&self.q, &self.qdot);
        let eps = self.params.coulomb_velocity_scale_rad_s;
        let mut a = *m;
        let mut g = JointVector::zeros();
        let mut stiff_v = JointVector::zeros();
        for i in 0..N {
            let v = self.qdot[i];
            let th = (v / eps).tanh();
            let friction = self.damping_nms_per_rad[i] * v + self.coulomb_nm[i] * th;
            let slope = self.damping_nms_per_rad[i] + self.coulomb_nm[i] / eps * (1.0 - th * th);
            let stop = self.stop(i, self.q[i], v, m[(i, i)]);
            g[i] = -bias[i] - friction + stop.torque_nm;
            a[(i, i)] += h * (slope + stop.damping) + h * h * stop.stiffness;
            stiff_v[i] = stop.stiffness * v;
        }
        let chol = Cholesky::new(a).ok_or(StepError::Diverged)?;
        Ok(Linearization { chol, g, stiff_v })
    }

    /// Solves one sub-step with external torque `tau_ext` = sat(τ) + τ_d and advances the
    /// state: `Δq̇ = A⁻¹·h·(τ_ext + g − h·K_s q̇)`, `q̇ += Δq̇`, `q += h·q̇`.
    #[inline]
    fn apply(&mut self, lin: &Linearization<N>, tau_ext: &JointVector<N>, h: f64) {
        let mut rhs = JointVector::<N>::zeros();
        for i in 0..N {
            rhs[i] = h * ((tau_ext[i] + lin.g[i]) - h * lin.stiff_v[i]);
        }
        let dv = lin.chol.solve(&rhs);
        self.qdot += dv;
        self.q += self.qdot * h;
    }

    /// The one-sided spring-damper stop of joint `i`: it only ever pushes back inside.
    #[inline]
    fn stop(&self, i: usize, q: f64, v: f64, m_ii: f64) -> Stop {
        let k = self.params.stop_stiffness_nm_per_rad;
        let (penetration, pushes_positive) = if q > self.upper_rad[i] {
            (q - self.upper_rad[i], false)
        } else if q < self.lower_rad[i] {
            (q - self.lower_rad[i], true)
        } else {
            return Stop::NONE;
        };
        let c = self.params.stop_damping_ratio * 2.0 * (k * m_ii.max(0.0)).sqrt();
        let torque_nm = -k * penetration - c * v;
        if (torque_nm > 0.0) == pushes_positive {
            Stop {
                torque_nm,
                stiffness: k,
                damping: c,
            }
        } else {
            Stop::NONE
        }
    }

    fn outside_limits(&self) -> bool {
        (0..N).any(|i| self.q[i] > self.upper_rad[i] || self.q[i] < self.lower_rad[i])
    }

    /// Joint positions, rad.
    pub fn q(&self) -> &JointVector<N> {
        &self.q
    }

    /// Joint velocities, rad/s.
    pub fn qdot(&self) -> &JointVector<N> {
        &self.qdot
    }

    /// Torque the motors applied in the last step (after saturation; zero when braked), N·m.
    pub fn applied_torque_nm(&self) -> &JointVector<N> {
        &self.tau_applied
    }

    /// The disturbance τ_d applied during the last step (its mid-step value), N·m.
    pub fn disturbance_torque_nm(&self) -> &JointVector<N> {
        &self.tau_disturbance
    }

    /// Simulated time, ns.
    pub fn sim_time_ns(&self) -> u64 {
        self.sim_time_ns
    }

    /// Simulated time, s.
    pub fn sim_time_s(&self) -> f64 {
        self.sim_time_ns as f64 * 1e-9
    }

    /// Braking, stop contact and saturation flags.
    pub fn flags(&self) -> SimFlags {
        self.flags
    }

    /// Effort limits in force (the nominal model's), N·m.
    pub fn effort_limits_nm(&self) -> &[f64; N] {
        &self.effort_nm
    }

    /// Viscous damping per joint in force (URDF damping + extra viscous friction), N·m·s/rad.
    pub fn damping_nms_per_rad(&self) -> &[f64; N] {
        &self.damping_nms_per_rad
    }

    /// The true plant's rigid-body model (payload, mass and COM errors applied).
    pub fn true_model(&self) -> &ArmModel<N> {
        &self.model
    }

    /// The parameters the plant was built with.
    pub fn params(&self) -> &PlantParams<N> {
        &self.params
    }

    /// Kinetic plus gravitational potential energy of the true plant, J (stops excluded).
    pub fn mechanical_energy_j(&self) -> f64 {
        self.model.kinetic_energy(&self.q, &self.qdot) + self.model.potential_energy(&self.q)
    }
}

#[derive(Debug, Clone, Copy)]
struct Stop {
    torque_nm: f64,
    stiffness: f64,
    damping: f64,
}

impl Stop {
    const NONE: Stop = Stop {
        torque_nm: 0.0,
        stiffness: 0.0,
        damping: 0.0,
    };
}

/// lfd-testkit's synthetic three-joint arm, for the unit tests.
#[cfg(test)]
mod test_arm {
    use lfd_model::ArmModel;
    use lfd_testkit::urdf::{THREE_JOINT, three_joint_spec};

    pub fn three_joint_arm() -> ArmModel<3> {
        ArmModel::from_urdf_str(THREE_JOINT, &three_joint_spec(), "three_joint.urdf")
            .expect("the synthetic arm loads")
    }
}
