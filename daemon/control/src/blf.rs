//! The barrier-Lyapunov control law of section III-D: γ (eq. 31), the torque (eq. 38) with the
//! CMAC compensation Ŵᵀ B, the update law (eq. 44), saturation and faults.

use nalgebra::{SMatrix, SVector};

use crate::cmac::{Cmac, CmacParams};
use crate::error::{ParamError, check, non_negative, positive};

/// The discontinuous robust term K_s sgn(e2) of eq. 38, or its boundary-layer replacement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SwitchingTerm {
    /// K_s sgn(e2), as printed; chatters in discrete time.
    Sign,
    /// K_s tanh(e2 / ε): continuous, equal to sgn outside a layer of width ε around e2 = 0.
    BoundaryLayer {
        /// ε, rad/s.
        width_rad_s: f64,
    },
}

impl SwitchingTerm {
    fn value(&self, e2: f64) -> f64 {
        match *self {
            SwitchingTerm::Sign => {
                if e2 > 0.0 {
                    1.0
                } else if e2 < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            SwitchingTerm::BoundaryLayer { width_rad_s } => (e2 / width_rad_s).tanh(),
        }
    }
}

/// When the controller reports a [`Fault`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultThresholds {
    /// Fault when |e1_i| reaches this fraction of k_b,i, before the barrier's singularity.
    pub error_fraction_of_bound: f64,
    /// Fault when a joint's torque has been saturated for longer than this, s.
    pub max_saturation_s: f64,
}

/// Gains and limits of [`BarrierLyapunov`], per joint. `Copy`: reduce config to this before the
/// loop. Units: k_e 1/s, k_p N·m·s/rad, k_s N·m, k_b rad, Γ (N·m)/(rad/s)/s per unit weight, κ
/// dimensionless per Γ·s (the σ-decay rate is Γκ, 1/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerParams<const N: usize> {
    /// K_e of eq. 31, 1/s. Near e1 = 0, γ = q̇_d - (k_e/2)·e1, so e1 converges at k_e/2.
    pub k_e: [f64; N],
    /// K_p1 of eq. 38, N·m·s/rad.
    pub k_p1: [f64; N],
    /// K_p2 of eq. 38, N·m·s/rad.
    pub k_p2: [f64; N],
    /// K_s of eq. 38, N·m (0 switches the term off).
    pub k_s: [f64; N],
    /// The output constraint k_b of eq. 29: |e1_i| < k_b,i, rad.
    pub k_b_rad: [f64; N],
    /// Γ of eq. 44, one learning rate per joint column of Ŵ.
    pub gamma: [f64; N],
    /// κ of eq. 44 (σ-modification), per joint column.
    pub kappa: [f64; N],
    /// Dead zone of the update law, rad/s: eq. 44 is driven by e2 shrunk towards zero by this
    /// much (sign(e2)·max(|e2| - δ, 0)), so Ŵ does not chase errors the bounded disturbance
    /// alone causes (the paper assumes a known bound τ̄_d); 0 turns it off.
    pub dead_zone_rad_s: [f64; N],
    /// The robust term of eq. 38.
    pub switching: SwitchingTerm,
    /// Torque saturation per joint, N·m.
    pub effort_limit_nm: [f64; N],
    /// When to fault.
    pub faults: FaultThresholds,
    /// The CMAC's shape.
    pub cmac: CmacParams<N>,
    /// Whether eq. 44 runs (off: Ŵ stays as it is, e.g. zero, for Fig. 11a/c).
    pub learning: bool,
}

impl<const N: usize> ControllerParams<N> {
    /// Checks every field; the error names the field, joint and allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        const POS: &str = "finite and > 0";
        for j in 0..N {
            check("k_e", Some(j), self.k_e[j], POS, positive)?;
            check("k_p1", Some(j), self.k_p1[j], POS, positive)?;
            check("k_p2", Some(j), self.k_p2[j], POS, positive)?;
            check("k_s", Some(j), self.k_s[j], "finite and >= 0", non_negative)?;
            check("k_b_rad", Some(j), self.k_b_rad[j], POS, positive)?;
            check("gamma", Some(j), self.gamma[j], POS, positive)?;
            check("kappa", Some(j), self.kappa[j], POS, positive)?;
            check(
                "dead_zone_rad_s",
                Some(j),
                self.dead_zone_rad_s[j],
                "finite and >= 0",
                non_negative,
            )?;
            check(
                "effort_limit_nm",
                Some(j),
                self.effort_limit_nm[j],
                POS,
                positive,
            )?;
        }
        if let SwitchingTerm::BoundaryLayer { width_rad_s } = self.switching {
            check("boundary_layer_rad_s", None, width_rad_s, POS, positive)?;
        }
        check(
            "faults.error_fraction_of_bound",
            None,
            self.faults.error_fraction_of_bound,
            "in (0, 1)",
            |v| v > 0.0 && v < 1.0,
        )?;
        check(
            "faults.max_saturation_s",
            None,
            self.faults.max_saturation_s,
            POS,
            positive,
        )?;
        self.cmac.validate()
    }
}

/// Why the controller wants the loop stopped. `Copy`, so the tick can hand it to a state machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// A state, setpoint or period was NaN or infinite (the torque is zero, Ŵ untouched).
    NonFiniteInput,
    /// |e1| of `joint` reached the configured fraction of k_b.
    ErrorBound {
        /// Joint index.
        joint: usize,
        /// Its tracking error e1, rad.
        e1_rad: f64,
    },
    /// `joint`'s torque stayed at its effort limit longer than allowed.
    SustainedSaturation {
        /// Joint index.
        joint: usize,
    },
}

impl std::fmt::Display for Fault {
    /// In words, for people: the joint and the quantity, not the variant's name.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFiniteInput => f.write_str("a non-finite state, setpoint or period"),
            Fault::ErrorBound { joint, e1_rad } => write!(
                f,
                "joint {joint}'s tracking error {e1_rad:.4} rad reached the barrier's fault fraction of k_b"
            ),
            Fault::SustainedSaturation { joint } => {
                write!(
                    f,
                    "joint {joint}'s torque stayed at its effort limit too long"
                )
            }
        }
    }
}

/// One tick's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerOutput<const N: usize> {
    /// Commanded torque after saturation, N·m.
    pub tau_nm: SVector<f64, N>,
    /// The CMAC's compensation Ŵᵀ B, N·m (already included in `tau_nm`).
    pub compensation_nm: SVector<f64, N>,
    /// e1 = q - q_d, rad.
    pub e1_rad: SVector<f64, N>,
    /// e2 = q̇ - γ, rad/s.
    pub e2_rad_s: SVector<f64, N>,
    /// Which joints' torques were clipped to the effort limit.
    pub saturated: [bool; N],
    /// The first fault found this tick, if any.
    pub fault: Option<Fault>,
}

/// sin(y)/y, with its Taylor series near 0 so it is exact and finite at y = 0 (and, in the
/// tick's usual range |y| < 0.05, cheaper than `sin`; the first omitted term is < 1e-16).
pub fn sinc(y: f64) -> f64 {
    if y.abs() < 0.05 {
        let y2 = y * y;
        1.0 - y2 / 6.0 * (1.0 - y2 / 20.0 * (1.0 - y2 / 42.0))
    } else {
        y.sin() / y
    }
}

/// 1/cos²(x) = 1 + tan²(x), by its series for |x| < 0.025 (first omitted term < 1e-16).
fn sec2(x: f64) -> f64 {
    if x.abs() < 0.025 {
        let x2 = x * x;
        1.0 + x2 * (1.0 + x2 * (2.0 / 3.0 + x2 * (17.0 / 45.0 + x2 * 62.0 / 315.0)))
    } else {
        let c = x.cos();
        1.0 / (c * c)
    }
}

/// The bracket of eq. 31, (k_b²/(e1 π)) sin(x) cos(x) with x = π e1²/(2k_b²), rewritten finite at
/// e1 = 0: sin x cos x = sin(2x)/2, and k_b²/(2π e1) = e1/(2·2x), so it equals (e1/2)·sinc(2x).
pub fn blf_gamma_term(e1_rad: f64, k_b_rad: f64) -> f64 {
    let y = std::f64::consts::PI * e1_rad * e1_rad / (k_b_rad * k_b_rad);
    0.5 * e1_rad * sinc(y)
}

/// The first term of eq. 38 (without its sign): e1 / cos²(π e1²/(2k_b²)); infinite at and
/// beyond the bound |e1| ≥ k_b, where the formula stops being a barrier.
pub fn blf_barrier_torque(e1_rad: f64, k_b_rad: f64) -> f64 {
    if e1_rad.abs() >= k_b_rad {
        return f64::INFINITY.copysign(e1_rad);
    }
    e1_rad * sec2(std::f64::consts::PI * e1_rad * e1_rad / (2.0 * k_b_rad * k_b_rad))
}

/// V1 of eq. 29: the barrier terms Σ k_b²/π tan(π e1²/(2k_b²)) plus the kinetic term ½ e2ᵀ M e2.
pub fn lyapunov_v1<const N: usize>(
    e1_rad: &SVector<f64, N>,
    e2_rad_s: &SVector<f64, N>,
    k_b_rad: &[f64; N],
    mass_matrix: &SMatrix<f64, N, N>,
) -> f64 {
    let barrier: f64 = (0..N)
        .map(|i| {
            let kb2 = k_b_rad[i] * k_b_rad[i];
            let x = std::f64::consts::PI * e1_rad[i] * e1_rad[i] / (2.0 * kb2);
            if x >= std::f64::consts::FRAC_PI_2 {
                f64::INFINITY
            } else {
                kb2 / std::f64::consts::PI * x.tan()
            }
        })
        .sum();
    barrier + 0.5 * (e2_rad_s.transpose() * mass_matrix * e2_rad_s)[(0, 0)]
}

/// The adaptive CMAC-NN controller with the barrier-Lyapunov law (eq. 31, 38, 44).
#[derive(Debug, Clone)]
pub struct BarrierLyapunov<const N: usize> {
    params: ControllerParams<N>,
    cmac: Cmac<N>,
    /// How long each joint's torque has been saturated without a break, s.
    saturated_s: [f64; N],
}

impl<const N: usize> BarrierLyapunov<N> {
    /// Validates `params` and allocates the CMAC (weights zero).
    pub fn new(params: ControllerParams<N>) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            cmac: Cmac::new(&params.cmac)?,
            params,
            saturated_s: [0.0; N],
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &ControllerParams<N> {
        &self.params
    }

    /// The CMAC (for column norms, Fig. 11f).
    pub fn cmac(&self) -> &Cmac<N> {
        &self.cmac
    }

    /// Mutable CMAC access (e.g. to clear the weights between experiments).
    pub fn cmac_mut(&mut self) -> &mut Cmac<N> {
        &mut self.cmac
    }

    /// Switches eq. 44 on or off; Ŵ is kept either way.
    pub fn set_learning(&mut self, on: bool) {
        self.params.learning = on;
    }

    /// Clears the saturation timers (after a fault has been handled).
    pub fn reset_faults(&mut self) {
        self.saturated_s = [0.0; N];
    }

    /// eq. 31: γ = -K_e (e1/2) sinc(π e1²/k_b²) + q̇_d; e2 = q̇ - γ.
    #[inline]
    fn e2(
        &self,
        e1: &SVector<f64, N>,
        qdot_rad_s: &SVector<f64, N>,
        qdot_d_rad_s: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let p = &self.params;
        SVector::<f64, N>::from_fn(|i, _| {
            let gamma_i = -p.k_e[i] * blf_gamma_term(e1[i], p.k_b_rad[i]) + qdot_d_rad_s[i];
            qdot_rad_s[i] - gamma_i
        })
    }

    /// eq. 38 for joint `i`, before saturation.
    #[inline]
    fn raw_torque(&self, i: usize, e1: f64, e2: f64, compensation: f64) -> f64 {
        let p = &self.params;
        -blf_barrier_torque(e1, p.k_b_rad[i])
            - (p.k_p1[i] + p.k_p2[i]) * e2
            - p.k_s[i] * p.switching.value(e2)
            + compensation
    }

    /// The saturated torque [`tick`](Self::tick) would command for these inputs, bit for bit,
    /// without changing anything: no update law, no saturation timers, no CMAC bookkeeping
    /// ([`Cmac::evaluate_dry`]). It runs the tick's arithmetic on the rows the tick will read,
    /// so a loop can warm its caches with it while it waits. Non-finite inputs give zeros.
    pub fn torque_dry(
        &self,
        q_rad: &SVector<f64, N>,
        qdot_rad_s: &SVector<f64, N>,
        q_d_rad: &SVector<f64, N>,
        qdot_d_rad_s: &SVector<f64, N>,
        qddot_d_rad_s2: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let finite = |v: &SVector<f64, N>| v.iter().all(|x| x.is_finite());
        if !(finite(q_rad)
            && finite(qdot_rad_s)
            && finite(q_d_rad)
            && finite(qdot_d_rad_s)
            && finite(qddot_d_rad_s2))
        {
            return SVector::zeros();
        }
        let e1 = q_rad - q_d_rad;
        let e2 = self.e2(&e1, qdot_rad_s, qdot_d_rad_s);
        let compensation = self
            .cmac
            .evaluate_dry(q_d_rad, qdot_d_rad_s, qddot_d_rad_s2);
        SVector::<f64, N>::from_fn(|i, _| {
            let limit = self.params.effort_limit_nm[i];
            self.raw_torque(i, e1[i], e2[i], compensation[i])
                .clamp(-limit, limit)
        })
    }

    /// One control period: torque for state (q, q̇) tracking (q_d, q̇_d, q̈_d), then one step
    /// of the update law if learning is on. Allocation-free; faults are returned, never panicked.
    pub fn tick(
        &mut self,
        q_rad: &SVector<f64, N>,
        qdot_rad_s: &SVector<f64, N>,
        q_d_rad: &SVector<f64, N>,
        qdot_d_rad_s: &SVector<f64, N>,
        qddot_d_rad_s2: &SVector<f64, N>,
        dt_s: f64,
    ) -> ControllerOutput<N> {
        let p = &self.params;
        let e1 = q_rad - q_d_rad;
        let finite = |v: &SVector<f64, N>| v.iter().all(|x| x.is_finite());
        if !(finite(q_rad)
            && finite(qdot_rad_s)
            && finite(q_d_rad)
            && finite(qdot_d_rad_s)
            && finite(qddot_d_rad_s2)
            && dt_s.is_finite()
            && dt_s > 0.0)
        {
            self.saturated_s = [0.0; N];
            return ControllerOutput {
                tau_nm: SVector::zeros(),
                compensation_nm: SVector::zeros(),
                e1_rad: e1,
                e2_rad_s: SVector::zeros(),
                saturated: [false; N],
                fault: Some(Fault::NonFiniteInput),
            };
        }
        let e2 = self.e2(&e1, qdot_rad_s, qdot_d_rad_s);
        let compensation = self.cmac.evaluate(q_d_rad, qdot_d_rad_s, qddot_d_rad_s2);
        let mut tau = SVector::<f64, N>::zeros();
        let mut saturated = [false; N];
        let mut fault = None;
        for i in 0..N {
            let raw = self.raw_torque(i, e1[i], e2[i], compensation[i]);
            let limit = p.effort_limit_nm[i];
            tau[i] = raw.clamp(-limit, limit);
            saturated[i] = raw.abs() > limit;
            self.saturated_s[i] = if saturated[i] {
                self.saturated_s[i] + dt_s
            } else {
                0.0
            };
            if fault.is_none() && e1[i].abs() >= p.faults.error_fraction_of_bound * p.k_b_rad[i] {
                fault = Some(Fault::ErrorBound {
                    joint: i,
                    e1_rad: e1[i],
                });
            }
        }
        if fault.is_none() {
            fault = (0..N)
                .find(|&i| self.saturated_s[i] > p.faults.max_saturation_s)
                .map(|joint| Fault::SustainedSaturation { joint });
        }
        if p.learning {
            // eq. 44, after the torque used this period's Ŵ, with the dead zone.
            let e2_adapt = SVector::<f64, N>::from_fn(|i, _| {
                (e2[i].abs() - p.dead_zone_rad_s[i])
                    .max(0.0)
                    .copysign(e2[i])
            });
            self.cmac.adapt(&e2_adapt, &p.gamma, &p.kappa, dt_s);
        }
        ControllerOutput {
            tau_nm: tau,
            compensation_nm: compensation,
            e1_rad: e1,
            e2_rad_s: e2,
            saturated,
            fault,
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn faults_read_as_words_naming_the_joint() {
        let f = super::Fault::ErrorBound {
            joint: 3,
            e1_rad: 0.1834,
        };
        assert_eq!(
            f.to_string(),
            "joint 3's tracking error 0.1834 rad reached the barrier's fault fraction of k_b"
        );
        let s = super::Fault::SustainedSaturation { joint: 6 }.to_string();
        assert!(
            s.starts_with("joint 6's torque") && !s.contains("Saturation"),
            "{s}"
        );
    }

    use super::*;
    use crate::design::JointLimits;
    use lfd_prng::SplitMix64;
    use std::f64::consts::PI;

    type V2 = SVector<f64, 2>;

    /// The printed bracket of eq. 31, singular at e1 = 0.
    fn gamma_raw(e1: f64, kb: f64) -> f64 {
        let x = PI * e1 * e1 / (2.0 * kb * kb);
        kb * kb / (e1 * PI) * x.sin() * x.cos()
    }

    #[test]
    fn gamma_matches_raw_formula_away_from_zero() {
        let mut rng = SplitMix64::new(11);
        for _ in 0..10_000 {
            let kb = rng.uniform(0.01, 1.0);
            let e1 = rng.uniform(1e-3, 0.999)
                * kb
                * if rng.uniform(0.0, 1.0) < 0.5 {
                    -1.0
                } else {
                    1.0
                };
            let (a, b) = (blf_gamma_term(e1, kb), gamma_raw(e1, kb));
            assert!(
                (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                "e1={e1} kb={kb}: {a} vs {b}"
            );
        }
    }

    #[test]
    fn gamma_matches_series_near_zero_and_is_finite_at_zero() {
        assert_eq!(blf_gamma_term(0.0, 0.2), 0.0);
        assert_eq!(blf_gamma_term(-0.0, 0.2), 0.0);
        let kb = 0.2;
        for k in 0..200 {
            let e1 = 1e-12 * 1.2f64.powi(k);
            if e1 > 0.02 {
                break;
            }
            // (e1/2)(1 - y²/6 + y⁴/120), y = π e1²/k_b².
            let y = PI * e1 * e1 / (kb * kb);
            let series = 0.5 * e1 * (1.0 - y * y / 6.0 + y.powi(4) / 120.0 - y.powi(6) / 5040.0);
            let g = blf_gamma_term(e1, kb);
            assert!((g - series).abs() <= 2e-16 * e1, "e1={e1}: {g} vs {series}");
            assert_eq!(blf_gamma_term(-e1, kb), -g);
        }
        // Continuous across the series/closed-form switch at y = 0.05: the series just below
        // agrees with sin(y)/y there to rounding.
        for y in [0.05 * (1.0 - 1e-12), 0.05, 0.05 * (1.0 + 1e-12)] {
            assert!((sinc(y) - y.sin() / y).abs() <= 2e-16, "y={y}");
        }
    }

    #[test]
    fn barrier_torque_matches_printed_formula() {
        let mut rng = SplitMix64::new(5);
        for _ in 0..10_000 {
            let kb = rng.uniform(0.01, 1.0);
            let e1 = rng.uniform(-0.999, 0.999) * kb;
            let c = (PI * e1 * e1 / (2.0 * kb * kb)).cos();
            let raw = e1 / (c * c);
            let b = blf_barrier_torque(e1, kb);
            assert!(
                (b - raw).abs() <= 1e-12 * raw.abs(),
                "e1={e1} kb={kb}: {b} vs {raw}"
            );
        }
        // Continuous across the series switch at x = 0.025.
        let kb = 0.2;
        let e_switch = (0.025 * 2.0 * kb * kb / PI).sqrt();
        let (lo, hi) = (e_switch * (1.0 - 1e-12), e_switch * (1.0 + 1e-12));
        let (a, b) = (blf_barrier_torque(lo, kb), blf_barrier_torque(hi, kb));
        assert!(
            (b - a).abs() <= 1e-14 * a.abs() + 2.0 * (hi - lo),
            "{a} vs {b}"
        );
    }

    #[test]
    fn barrier_torque_is_e1_near_zero_and_infinite_at_bound() {
        assert_eq!(blf_barrier_torque(0.0, 0.2), 0.0);
        assert!((blf_barrier_torque(1e-4, 0.2) - 1e-4).abs() < 1e-12);
        assert!(blf_barrier_torque(0.199_999, 0.2) > 1e3);
        assert_eq!(blf_barrier_torque(0.2, 0.2), f64::INFINITY);
        assert_eq!(blf_barrier_torque(-0.3, 0.2), f64::NEG_INFINITY);
    }

    fn params2() -> ControllerParams<2> {
        let limits = [JointLimits {
            lower_rad: -2.0,
            upper_rad: 2.0,
            velocity_rad_s: 2.0,
            effort_nm: 50.0,
        }; 2];
        ControllerParams::for_arm(&limits, &[0.5, 0.05])
    }

    /// A decoupled 2-DOF plant M q̈ = τ + τ_ext with constant diagonal M, integrated exactly
    /// for piecewise-constant torque.
    struct Decoupled {
        m: [f64; 2],
        q: V2,
        v: V2,
    }

    impl Decoupled {
        fn step(&mut self, tau: &V2, ext: &V2, dt: f64) {
            for i in 0..2 {
                let a = (tau[i] + ext[i]) / self.m[i];
                self.q[i] += self.v[i] * dt + 0.5 * a * dt * dt;
                self.v[i] += a * dt;
            }
        }
    }

    /// Nominal case (no uncertainty, constant q_d, so H = 0 and W* = 0): V = V1 (eq. 29) + V2
    /// (eq. 42, here ½ Σ_j ‖Ŵ_j‖²/Γ_j) decreases every tick and falls by orders of magnitude.
    #[test]
    fn lyapunov_function_decreases_in_nominal_case() {
        let mut p = params2();
        p.k_e = [20.0; 2];
        // The proof is for eq. 44 as printed (no dead zone) and without saturation.
        p.effort_limit_nm = [1e4; 2];
        p.dead_zone_rad_s = [0.0; 2];
        let mut c = BarrierLyapunov::new(p).unwrap();
        let mut plant = Decoupled {
            m: [0.5, 0.05],
            q: V2::new(0.1, -0.08),
            v: V2::zeros(),
        };
        let m = SMatrix::<f64, 2, 2>::from_diagonal(&V2::new(0.5, 0.05));
        let q_d = V2::new(0.0, 0.0);
        let z = V2::zeros();
        let dt = 1e-4;
        let v_of = |c: &BarrierLyapunov<2>, e1: &V2, e2: &V2| {
            let n = c.cmac().column_norms();
            lyapunov_v1(e1, e2, &p.k_b_rad, &m)
                + 0.5 * (n[0] * n[0] / p.gamma[0] + n[1] * n[1] / p.gamma[1])
        };
        let mut prev = f64::INFINITY;
        let mut v0 = 0.0;
        for k in 0..20_000 {
            let out = c.tick(&plant.q, &plant.v, &q_d, &z, &z, dt);
            assert_eq!(out.fault, None);
            assert_eq!(out.saturated, [false; 2]);
            // V at the state of this tick, with Ŵ as used for this tick's torque.
            let v = if k % 50 == 0 {
                // column_norms sweeps the table: sample, but compare consecutive samples.
                let v = v_of(&c, &out.e1_rad, &out.e2_rad_s);
                if k == 0 {
                    v0 = v;
                }
                assert!(
                    v <= prev * (1.0 + 1e-9),
                    "V rose at tick {k}: {prev} -> {v}"
                );
                prev = v;
                v
            } else {
                prev
            };
            let _ = v;
            plant.step(&out.tau_nm, &z, dt);
        }
        assert!(prev < 1e-3 * v0, "V fell only from {v0} to {prev}");
    }

    #[test]
    fn error_bound_fault_fires_before_the_bound() {
        let p = params2();
        let mut c = BarrierLyapunov::new(p).unwrap();
        let z = V2::zeros();
        let kb = p.k_b_rad[0];
        let frac = p.faults.error_fraction_of_bound;
        let out = c.tick(&V2::new(0.99 * frac * kb, 0.0), &z, &z, &z, &z, 1e-3);
        assert_eq!(out.fault, None);
        let out = c.tick(&V2::new(0.0, -frac * kb), &z, &z, &z, &z, 1e-3);
        assert_eq!(
            out.fault,
            Some(Fault::ErrorBound {
                joint: 1,
                e1_rad: -frac * kb
            })
        );
        // In closed loop: a disturbance beyond the effort limit pushes e1 out; the fault is
        // reported while |e1| is still below k_b.
        let mut c = BarrierLyapunov::new(p).unwrap();
        let mut plant = Decoupled {
            m: [0.5, 0.05],
            q: V2::zeros(),
            v: V2::zeros(),
        };
        let push = V2::new(80.0, 0.0);
        let mut faulted_at = None;
        for k in 0..5000 {
            let out = c.tick(&plant.q, &plant.v, &z, &z, &z, 1e-3);
            if let Some(Fault::ErrorBound { joint, e1_rad }) = out.fault {
                assert_eq!(joint, 0);
                assert!(e1_rad.abs() < kb);
                faulted_at = Some(k);
                break;
            }
            assert!(plant.q[0].abs() < kb, "passed k_b without a fault");
            plant.step(&out.tau_nm, &push, 1e-3);
        }
        assert!(faulted_at.is_some());
    }

    #[test]
    fn torque_saturates_and_sustained_saturation_faults() {
        let mut p = params2();
        p.faults.error_fraction_of_bound = 0.99;
        p.learning = false;
        let mut c = BarrierLyapunov::new(p).unwrap();
        let z = V2::zeros();
        // A large velocity error alone saturates joint 0 while e1 stays small.
        let qdot = V2::new(-10.0, 0.0);
        let mut first_fault: Option<(usize, Option<Fault>)> = None;
        for k in 0..1000 {
            let out = c.tick(&z, &qdot, &z, &z, &z, 1e-3);
            assert_eq!(out.tau_nm[0], p.effort_limit_nm[0]);
            assert_eq!(out.saturated, [true, false]);
            if out.fault.is_some() {
                first_fault = Some((k, out.fault));
                break;
            }
        }
        let (k, f) = first_fault.unwrap();
        assert_eq!(f, Some(Fault::SustainedSaturation { joint: 0 }));
        let expected = (p.faults.max_saturation_s / 1e-3).round() as usize;
        assert!(
            k.abs_diff(expected) <= 1,
            "fault at tick {k}, expected {expected}"
        );
        // One unsaturated tick resets the timer.
        let out = c.tick(&z, &z, &z, &z, &z, 1e-3);
        assert_eq!(out.fault, None);
    }

    #[test]
    fn non_finite_input_faults_with_zero_torque_and_untouched_weights() {
        let mut c = BarrierLyapunov::new(params2()).unwrap();
        let z = V2::zeros();
        for _ in 0..100 {
            c.tick(&V2::new(0.01, 0.02), &z, &z, &z, &z, 1e-3);
        }
        let before = c.cmac().column_norms();
        assert!(before.norm() > 0.0);
        for bad in [f64::NAN, f64::INFINITY] {
            let out = c.tick(&V2::new(bad, 0.0), &z, &z, &z, &z, 1e-3);
            assert_eq!(out.fault, Some(Fault::NonFiniteInput));
            assert_eq!(out.tau_nm, V2::zeros());
            let out = c.tick(&z, &z, &z, &z, &V2::new(0.0, bad), 1e-3);
            assert_eq!(out.fault, Some(Fault::NonFiniteInput));
            let out = c.tick(&z, &z, &z, &z, &z, bad);
            assert_eq!(out.fault, Some(Fault::NonFiniteInput));
        }
        assert_eq!(c.cmac().column_norms(), before);
    }

    #[test]
    fn sign_and_boundary_layer_switching() {
        assert_eq!(SwitchingTerm::Sign.value(0.3), 1.0);
        assert_eq!(SwitchingTerm::Sign.value(-1e-9), -1.0);
        assert_eq!(SwitchingTerm::Sign.value(0.0), 0.0);
        let b = SwitchingTerm::BoundaryLayer { width_rad_s: 0.1 };
        assert!((b.value(0.01) - (0.1f64).tanh()).abs() < 1e-15);
        assert!(b.value(5.0) > 0.999_999);
    }

    #[test]
    fn validation_errors_name_field_joint_and_range() {
        let ok = params2();
        assert_eq!(ok.validate(), Ok(()));
        type Spoil = fn(&mut ControllerParams<2>);
        let cases: [(&str, Option<usize>, Spoil); 13] = [
            ("dead_zone_rad_s", Some(1), |p| p.dead_zone_rad_s[1] = -1.0),
            ("k_e", Some(1), |p| p.k_e[1] = 0.0),
            ("k_p1", Some(0), |p| p.k_p1[0] = -1.0),
            ("k_p2", Some(1), |p| p.k_p2[1] = f64::NAN),
            ("k_s", Some(0), |p| p.k_s[0] = -0.1),
            ("k_b_rad", Some(1), |p| p.k_b_rad[1] = 0.0),
            ("gamma", Some(0), |p| p.gamma[0] = f64::INFINITY),
            ("kappa", Some(1), |p| p.kappa[1] = 0.0),
            ("effort_limit_nm", Some(0), |p| p.effort_limit_nm[0] = 0.0),
            ("boundary_layer_rad_s", None, |p| {
                p.switching = SwitchingTerm::BoundaryLayer { width_rad_s: 0.0 }
            }),
            ("faults.error_fraction_of_bound", None, |p| {
                p.faults.error_fraction_of_bound = 1.0
            }),
            ("faults.max_saturation_s", None, |p| {
                p.faults.max_saturation_s = -1.0
            }),
            ("cmac.layers", None, |p| p.cmac.layers = 1000),
        ];
        for (field, joint, spoil) in cases {
            let mut p = ok;
            spoil(&mut p);
            let e = p.validate().unwrap_err();
            assert_eq!((e.field, e.joint), (field, joint), "{e}");
            assert!(BarrierLyapunov::new(p).is_err());
            assert!(e.to_string().contains(field));
        }
        let mut p = ok;
        p.k_s = [0.0; 2];
        p.switching = SwitchingTerm::Sign;
        assert_eq!(p.validate(), Ok(()));
    }

    /// The dry torque is the next tick's torque bit for bit, on a trained controller whose
    /// rows lag behind their decay (moving references, learning on), and changes nothing: a
    /// controller that ran it between ticks ticks exactly like one that did not.
    #[test]
    fn dry_torque_is_the_next_ticks_torque_and_changes_nothing() {
        let p = params2();
        let mut warmed = BarrierLyapunov::new(p).unwrap();
        let mut plain = BarrierLyapunov::new(p).unwrap();
        let mut rng = SplitMix64::new(18);
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let q_d = V2::new(0.5 * t.sin(), -0.3 * (2.0 * t).cos());
            let qd_d = V2::new(0.5 * t.cos(), 0.6 * (2.0 * t).sin());
            let qdd_d = V2::new(-0.5 * t.sin(), 1.2 * (2.0 * t).cos());
            let q = q_d + V2::new(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05));
            let qd = qd_d + V2::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
            let dry = warmed.torque_dry(&q, &qd, &q_d, &qd_d, &qdd_d);
            let a = warmed.tick(&q, &qd, &q_d, &qd_d, &qdd_d, 1e-3);
            let b = plain.tick(&q, &qd, &q_d, &qd_d, &qdd_d, 1e-3);
            for i in 0..2 {
                assert_eq!(
                    dry[i].to_bits(),
                    a.tau_nm[i].to_bits(),
                    "tick {k} joint {i}"
                );
                assert_eq!(
                    a.tau_nm[i].to_bits(),
                    b.tau_nm[i].to_bits(),
                    "tick {k} joint {i}"
                );
            }
            assert_eq!(a.fault, b.fault);
        }
        assert!(
            warmed.cmac().column_norms_tracked().norm() > 0.0,
            "it learned"
        );
        assert_eq!(
            warmed.cmac().column_norms_tracked(),
            plain.cmac().column_norms_tracked()
        );
        let nan = V2::new(f64::NAN, 0.0);
        assert_eq!(warmed.torque_dry(&nan, &nan, &nan, &nan, &nan), V2::zeros());
    }
}
