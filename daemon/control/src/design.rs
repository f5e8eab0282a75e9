//! The controller's gain design from the arm model: effort and velocity limits from the joints,
//! gains scaled by each joint's effective inertia at a neutral pose, and a gravity envelope that
//! refuses an arm too weak to hold itself.
//!
//! Every per-joint gain is the joint's nominal inertia m_j times a rate (the constants below),
//! so all joints get similar closed-loop time constants although their inertias differ by a
//! factor of 25 on Baxter (s1 vs w2).
//!
//! m_j is the *effective* inertia 1/(M⁻¹)_jj (what joint j feels with the others free), not
//! M_jj: the diagonal counts inertia that coupled joints share, and with K ∝ diag(M) the
//! e2-loop matrix M⁻¹K of Baxter at the neutral pose has an eigenvalue 12.9× the design rate
//! (unstable at 1 kHz for any useful rate); with 1/(M⁻¹)_jj its eigenvalues span 0.08–2.6×.
//! (M⁻¹·diag(1/(M⁻¹)_jj) has unit diagonal, so its eigenvalues sum to N: no mode of any arm is
//! faster than N times the design rate.)
//!
//! The gravity envelope only decides whether the arm can be designed for: the CMAC has no
//! output range to scale with it (Ŵᵀ B is bounded by eq. 44's σ-modification, the torque by
//! the effort limit), and the dead zone stays tied to the effort limit (see
//! [`DISTURBANCE_BOUND_FRACTION_OF_EFFORT`]).

use std::f64::consts::PI;

use lfd_model::{ArmModel, JointKind};
use nalgebra::{SMatrix, SVector};

use crate::blf::{ControllerParams, FaultThresholds, SwitchingTerm};
use crate::cmac::CmacParams;
use crate::error::{DesignError, positive};

/// Bandwidth of the e2 loop, 1/s: K_p1 + K_p2 = m_j · this. The fastest mode of M⁻¹K at
/// Baxter's neutral pose is 2.6× this, 520/s, about half of 1/Δt at 1 kHz: stable and well
/// damped in discrete time. Near e1 = 0 the loop is a PD with stiffness K·K_e/2 per joint.
pub const E2_BANDWIDTH_PER_S: f64 = 200.0;
/// K_e, 1/s (e1 converges along e2 = 0 at K_e/2). Near e1 = 0 each joint's error obeys
/// s² + 200 s + 200·K_e/2; K_e = 200/s gives ζ = 0.71 at ω = 141/s, twice the stiffness of
/// critical damping (100/s), which halves the error that dynamics the CMAC has not learned
/// yet leave while tracking (measured in BENCHMARKS.md).
pub const K_E_PER_S: f64 = 200.0;
/// Share of the e2 gain in K_p1 (the rest is K_p2).
pub const K_P1_SHARE: f64 = 0.5;
/// K_s = m_j · this, N·m per kg·m² (a robust term worth a modest acceleration).
pub const K_S_ACCEL_RAD_S2: f64 = 5.0;
/// Boundary layer width ε, rad/s.
pub const BOUNDARY_LAYER_RAD_S: f64 = 0.02;
/// Γ_j = (K_p1 + K_p2)_j · this: the CMAC's learning speed relative to the e2 gain.
pub const GAMMA_PER_E2_GAIN: f64 = 2.0;
/// σ-decay rate Γκ, 1/s (κ = this / Γ): slow, so learned compensation persists for minutes.
pub const LEAK_RATE_PER_S: f64 = 0.002;
/// The disturbance bound τ̄_d assumed per joint, as a fraction of its effort limit; the
/// update law's dead zone is the e2 this torque causes against the e2 gain, τ̄_d / (K_p1 + K_p2).
/// It does not grow with the gravity envelope: gravity is part of the unknown dynamics H that
/// Ŵᵀ B learns (eq. 24), and a dead zone sized by it would stop eq. 44 learning it.
pub const DISTURBANCE_BOUND_FRACTION_OF_EFFORT: f64 = 0.015;
/// Output constraint k_b, rad.
pub const K_B_RAD: f64 = 0.2;
/// Acceleration range of the CMAC's q̈_d axes, rad/s².
pub const ACCELERATION_RANGE_RAD_S2: f64 = 10.0;
/// Half a turn, rad. A joint without position limits (continuous) gets a CMAC position axis
/// of neutral ± this, one full turn centred on the working pose (the dynamics repeat every
/// turn; setpoints beyond it clamp to the axis' ends), and the gravity envelope samples no
/// joint further than this from neutral (one turn already holds every gravity load).
pub const HALF_TURN_RAD: f64 = PI;
/// Low-discrepancy (Halton) poses of the gravity envelope, on top of the neutral pose and the
/// corners of the limit box: 64² of them, a 64-step resolution over any pair of joints.
pub const GRAVITY_ENVELOPE_POSES: usize = 4096;
/// The corners of the limit box (2^N poses) are sampled up to this many joints.
pub const GRAVITY_ENVELOPE_MAX_CORNER_JOINTS: usize = 10;
/// Rounds of the coordinate search that refines each joint's largest sampled load (the step
/// halves in a round that finds nothing larger, from 1/8 of the sampled range): a sampled
/// maximum is a few per cent below the true one, the refined maximum within rounding of it.
pub const GRAVITY_ENVELOPE_REFINE_ROUNDS: usize = 40;

/// A joint's limits, as the robot description gives them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit, rad (finite: it bounds the CMAC's position axis).
    pub lower_rad: f64,
    /// Upper position limit, rad (finite).
    pub upper_rad: f64,
    /// Velocity limit, rad/s.
    pub velocity_rad_s: f64,
    /// Effort limit, N·m.
    pub effort_nm: f64,
}

impl<const N: usize> ControllerParams<N> {
    /// Defaults for an arm: gains scaled by each joint's nominal effective inertia 1/(M⁻¹)_jj at
    /// a typical pose, kg·m² (see [the module](self)), CMAC axes from the joint limits (which
    /// must be finite; [`design`](Self::design) chooses the range of a continuous joint).
    pub fn for_arm(limits: &[JointLimits; N], nominal_inertia_kgm2: &[f64; N]) -> Self {
        let k = nominal_inertia_kgm2.map(|m| m * E2_BANDWIDTH_PER_S);
        let gamma = k.map(|k| k * GAMMA_PER_E2_GAIN);
        Self {
            k_e: [K_E_PER_S; N],
            k_p1: k.map(|k| k * K_P1_SHARE),
            k_p2: k.map(|k| k * (1.0 - K_P1_SHARE)),
            k_s: nominal_inertia_kgm2.map(|m| m * K_S_ACCEL_RAD_S2),
            k_b_rad: [K_B_RAD; N],
            gamma,
            kappa: gamma.map(|g| LEAK_RATE_PER_S / g),
            dead_zone_rad_s: std::array::from_fn(|j| {
                DISTURBANCE_BOUND_FRACTION_OF_EFFORT * limits[j].effort_nm / k[j]
            }),
            switching: SwitchingTerm::BoundaryLayer {
                width_rad_s: BOUNDARY_LAYER_RAD_S,
            },
            effort_limit_nm: limits.map(|l| l.effort_nm),
            faults: FaultThresholds {
                error_fraction_of_bound: 0.9,
                max_saturation_s: 0.5,
            },
            cmac: CmacParams::from_limits(
                limits.map(|l| l.lower_rad),
                limits.map(|l| l.upper_rad),
                limits.map(|l| l.velocity_rad_s),
                [ACCELERATION_RANGE_RAD_S2; N],
            ),
            learning: true,
        }
    }

    /// The design for `model` (with any effort overrides already applied to it): effort and
    /// velocity limits from its joints, gains scaled by the effective inertias 1/(M⁻¹)_jj at
    /// `neutral_rad` ([`for_arm`](Self::for_arm)), CMAC position axes over the joint limits
    /// (neutral ± [`HALF_TURN_RAD`] for a continuous joint). Refused when a joint is
    /// prismatic, a limit is unusable, the neutral pose lies outside the limits, the mass
    /// matrix there is singular, or the [`gravity_envelope`] exceeds a joint's effort limit.
    pub fn design(model: &ArmModel<N>, neutral_rad: &[f64; N]) -> Result<Self, DesignError> {
        check_joints(model, neutral_rad)?;
        let m = model.mass_matrix(&SVector::from(*neutral_rad));
        let inertia = effective_inertia_named(model, &m)?;
        let envelope = gravity_envelope(model, neutral_rad)?;
        let joints = model.joints();
        for (j, info) in joints.iter().enumerate() {
            if envelope.load_nm[j] > info.effort_nm {
                return Err(DesignError::GravityExceedsEffort {
                    joint: info.name.clone(),
                    gravity_nm: envelope.load_nm[j],
                    effort_nm: info.effort_nm,
                    pose_rad: envelope.pose_rad[j].to_vec(),
                });
            }
        }
        let limits: [JointLimits; N] = std::array::from_fn(|j| {
            let info = &joints[j];
            let (lower_rad, upper_rad) = match info.kind {
                JointKind::Continuous => (
                    neutral_rad[j] - HALF_TURN_RAD,
                    neutral_rad[j] + HALF_TURN_RAD,
                ),
                JointKind::Revolute | JointKind::Prismatic => (info.lower_rad, info.upper_rad),
            };
            JointLimits {
                lower_rad,
                upper_rad,
                velocity_rad_s: info.velocity_rad_s,
                effort_nm: info.effort_nm,
            }
        });
        Ok(Self::for_arm(&limits, &inertia))
    }
}

/// Every joint revolute or continuous, with usable limits, and the neutral pose inside them.
fn check_joints<const N: usize>(
    model: &ArmModel<N>,
    neutral_rad: &[f64; N],
) -> Result<(), DesignError> {
    for (info, &q) in model.joints().iter().zip(neutral_rad) {
        let limit = |field, value, allowed| DesignError::JointLimit {
            joint: info.name.clone(),
            field,
            value,
            allowed,
        };
        if info.kind == JointKind::Prismatic {
            return Err(DesignError::UnsupportedJoint {
                joint: info.name.clone(),
                kind: "prismatic",
            });
        }
        if !positive(info.effort_nm) {
            return Err(limit("effort limit", info.effort_nm, "finite and > 0 N·m"));
        }
        if !positive(info.velocity_rad_s) {
            return Err(limit(
                "velocity limit",
                info.velocity_rad_s,
                "finite and > 0 rad/s",
            ));
        }
        if info.kind == JointKind::Revolute {
            if !info.lower_rad.is_finite() {
                return Err(limit("lower limit", info.lower_rad, "finite"));
            }
            if !(info.upper_rad.is_finite() && info.upper_rad > info.lower_rad) {
                return Err(limit(
                    "upper limit",
                    info.upper_rad,
                    "finite and > the lower limit",
                ));
            }
        }
        if !(q.is_finite() && q >= info.lower_rad && q <= info.upper_rad) {
            return Err(DesignError::NeutralPose {
                joint: info.name.clone(),
                value_rad: q,
                lower_rad: info.lower_rad,
                upper_rad: info.upper_rad,
            });
        }
    }
    Ok(())
}

/// The effective inertia 1/(M⁻¹)_jj of each joint from a mass matrix M(q), kg·m²: what
/// [`ControllerParams::for_arm`] expects (not the diagonal M_jj, see [the module](self)).
/// `None` if M is not invertible or a result is not finite and positive.
pub fn effective_inertia<const N: usize>(mass_matrix: &SMatrix<f64, N, N>) -> Option<[f64; N]> {
    let inv = mass_matrix.try_inverse()?;
    let out: [f64; N] = std::array::from_fn(|j| 1.0 / inv[(j, j)]);
    out.iter().all(|m| positive(*m)).then_some(out)
}

/// [`effective_inertia`], with the failing joint named.
fn effective_inertia_named<const N: usize>(
    model: &ArmModel<N>,
    mass_matrix: &SMatrix<f64, N, N>,
) -> Result<[f64; N], DesignError> {
    let inv = mass_matrix
        .try_inverse()
        .ok_or(DesignError::SingularMassMatrix)?;
    let out: [f64; N] = std::array::from_fn(|j| 1.0 / inv[(j, j)]);
    match out.iter().position(|m| !positive(*m)) {
        Some(j) => Err(DesignError::EffectiveInertia {
            joint: model.joints()[j].name.clone(),
            value_kgm2: out[j],
        }),
        None => Ok(out),
    }
}

/// The largest gravity load |G_j(q)| of each joint (eq. 22) over a deterministic set of poses
/// inside the joint limits, each within [`HALF_TURN_RAD`] of neutral.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityEnvelope<const N: usize> {
    /// max |G_j(q)| over the poses, N·m.
    pub load_nm: [f64; N],
    /// The pose at which joint j's largest load was found, rad.
    pub pose_rad: [[f64; N]; N],
    /// Number of poses evaluated.
    pub poses: usize,
}

/// The gravity envelope of `model` around `neutral_rad`: the neutral pose, the corners of the
/// sampled box (up to [`GRAVITY_ENVELOPE_MAX_CORNER_JOINTS`] joints) and
/// [`GRAVITY_ENVELOPE_POSES`] Halton points inside it, then for each joint a coordinate search
/// from its largest sample. The box is each joint's limits, narrowed to neutral ±
/// [`HALF_TURN_RAD`]. Refused, like [`ControllerParams::design`], for a prismatic joint, an
/// unusable limit or a neutral pose outside the limits.
pub fn gravity_envelope<const N: usize>(
    model: &ArmModel<N>,
    neutral_rad: &[f64; N],
) -> Result<GravityEnvelope<N>, DesignError> {
    check_joints(model, neutral_rad)?;
    let joints = model.joints();
    let lo: [f64; N] =
        std::array::from_fn(|j| joints[j].lower_rad.max(neutral_rad[j] - HALF_TURN_RAD));
    let hi: [f64; N] =
        std::array::from_fn(|j| joints[j].upper_rad.min(neutral_rad[j] + HALF_TURN_RAD));
    let load = |q: &[f64; N]| model.gravity(&SVector::from(*q)).map(f64::abs);

    let mut env = GravityEnvelope {
        load_nm: [0.0; N],
        pose_rad: [*neutral_rad; N],
        poses: 0,
    };
    let visit = |env: &mut GravityEnvelope<N>, q: [f64; N]| {
        let g = load(&q);
        env.poses += 1;
        for j in 0..N {
            if g[j] > env.load_nm[j] {
                env.load_nm[j] = g[j];
                env.pose_rad[j] = q;
            }
        }
    };
    visit(&mut env, *neutral_rad);
    if N <= GRAVITY_ENVELOPE_MAX_CORNER_JOINTS {
        for corner in 0..1u64 << N {
            visit(
                &mut env,
                std::array::from_fn(|j| if corner >> j & 1 == 0 { lo[j] } else { hi[j] }),
            );
        }
    }
    let bases: [u64; N] = std::array::from_fn(nth_prime);
    for i in 1..=GRAVITY_ENVELOPE_POSES as u64 {
        visit(
            &mut env,
            std::array::from_fn(|j| lo[j] + radical_inverse(i, bases[j]) * (hi[j] - lo[j])),
        );
    }
    // Pattern search on |G_j| alone from joint j's best pose, clamped to the box.
    for j in 0..N {
        let mut q = env.pose_rad[j];
        let mut best = env.load_nm[j];
        let mut step: [f64; N] = std::array::from_fn(|k| (hi[k] - lo[k]) / 8.0);
        for _ in 0..GRAVITY_ENVELOPE_REFINE_ROUNDS {
            let mut improved = false;
            for k in 0..N {
                for dir in [1.0, -1.0] {
                    let mut trial = q;
                    trial[k] = (q[k] + dir * step[k]).clamp(lo[k], hi[k]);
                    let g = load(&trial)[j];
                    env.poses += 1;
                    if g > best {
                        (best, q, improved) = (g, trial, true);
                    }
                }
            }
            if !improved {
                step = step.map(|s| s * 0.5);
            }
        }
        env.load_nm[j] = best;
        env.pose_rad[j] = q;
    }
    Ok(env)
}

/// The `n`-th prime (0 → 2), the base of the Halton sequence's `n`-th coordinate.
fn nth_prime(n: usize) -> u64 {
    (2u64..)
        .filter(|&p| (2..p).take_while(|d| d * d <= p).all(|d| p % d != 0))
        .nth(n)
        .expect("the primes are infinite")
}

/// Van der Corput's radical inverse of `i` in `base`: its digits mirrored behind the point,
/// in [0, 1).
fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let inv = 1.0 / base as f64;
    let (mut digit_weight, mut out) = (inv, 0.0);
    while i > 0 {
        out += digit_weight * (i % base) as f64;
        i /= base;
        digit_weight *= inv;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    // lfd-testkit's two-link arm pitching about y under gravity −z (upper arm 4 kg over 0.5 m,
    // forearm 2 kg over 0.4 m, centres of mass at half length), standing up at q = 0.
    use lfd_testkit::urdf::G_MPS2 as G;
    use lfd_testkit::urdf::pitch_two_link::{
        self, BARE_CONTINUOUS_ELBOW, CONTINUOUS_ELBOW, ELBOW, PRISMATIC_ELBOW, urdf as two_link,
    };

    /// Shoulder's load with the arm stretched horizontally: g (m1 0.25 + m2 (0.5 + 0.2)).
    const SHOULDER_MAX_NM: f64 = G * (4.0 * 0.25 + 2.0 * 0.7);
    /// Elbow's: g m2 0.2.
    const ELBOW_MAX_NM: f64 = G * 2.0 * 0.2;

    fn model(xml: &str) -> ArmModel<2> {
        ArmModel::from_urdf_str(xml, &pitch_two_link::spec(), "two_link").unwrap()
    }

    fn baxter_left() -> ArmModel<7> {
        lfd_testkit::baxter_left()
    }

    fn baxter_neutral_rad() -> [f64; 7] {
        lfd_testkit::preset("baxter-left").neutral()
    }

    #[test]
    fn two_link_design_takes_limits_inertia_and_finds_the_horizontal_load() {
        let m = model(&two_link(50.0, -3.0, 3.0, ELBOW));
        let neutral = [0.3, -0.4];
        let p = ControllerParams::design(&m, &neutral).unwrap();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.effort_limit_nm, [50.0, 20.0]);
        assert_eq!(p.cmac.position_rad[0].low, -3.0);
        assert_eq!(p.cmac.position_rad[1].high, 2.5);
        assert_eq!(p.cmac.velocity_rad_s[1].high, 3.0);
        let inertia = effective_inertia(&m.mass_matrix(&SVector::from(neutral))).unwrap();
        for j in 0..2 {
            assert_eq!(p.k_p1[j] + p.k_p2[j], inertia[j] * E2_BANDWIDTH_PER_S);
        }
        // Both horizontal poses (q1 = ±π/2, q2 = 0) lie inside the limits.
        let env = gravity_envelope(&m, &neutral).unwrap();
        assert!(
            (env.load_nm[0] - SHOULDER_MAX_NM).abs() < 1e-6 * SHOULDER_MAX_NM,
            "{env:?}"
        );
        assert!(
            (env.load_nm[1] - ELBOW_MAX_NM).abs() < 1e-6 * ELBOW_MAX_NM,
            "{env:?}"
        );
        let pose = env.pose_rad[0];
        assert!((pose[0].abs() - PI / 2.0).abs() < 1e-3 && pose[1].abs() < 1e-3);
    }

    #[test]
    fn the_envelope_stays_inside_the_limits() {
        // The shoulder stops 0.6 rad short of horizontal: its largest load is at the limit,
        // with the elbow bent forward as far as it goes towards horizontal (q1 + q2 = π/2).
        let m = model(&two_link(50.0, -0.5, 1.0, ELBOW));
        let env = gravity_envelope(&m, &[0.0, 0.0]).unwrap();
        let expected = G * (4.0 * 0.25 * 1f64.sin() + 2.0 * 0.5 * 1f64.sin() + 2.0 * 0.2);
        assert!(
            (env.load_nm[0] - expected).abs() < 1e-6 * expected,
            "{} vs {expected}",
            env.load_nm[0]
        );
        assert!((env.pose_rad[0][0] - 1.0).abs() < 1e-9);
        for pose in env.pose_rad {
            assert!((-0.5..=1.0).contains(&pose[0]) && (-2.5..=2.5).contains(&pose[1]));
        }
    }

    #[test]
    fn an_arm_too_weak_for_its_own_weight_is_refused_with_the_joint_named() {
        let weak = 21.0;
        assert!(weak < SHOULDER_MAX_NM);
        let m = model(&two_link(weak, -3.0, 3.0, ELBOW));
        let e = ControllerParams::design(&m, &[0.0, 0.0]).unwrap_err();
        let DesignError::GravityExceedsEffort {
            joint,
            gravity_nm,
            effort_nm,
            pose_rad,
        } = &e
        else {
            panic!("{e}")
        };
        assert_eq!(joint, "shoulder");
        assert_eq!(*effort_nm, weak);
        assert!((gravity_nm - SHOULDER_MAX_NM).abs() < 1e-6 * SHOULDER_MAX_NM);
        assert_eq!(pose_rad.len(), 2);
        let text = e.to_string();
        assert!(
            text.starts_with("joint \"shoulder\": gravity load 23.54 N·m"),
            "{text}"
        );
        assert!(text.contains("exceeds its effort limit 21 N·m"), "{text}");
        // Held at the horizontal load exactly: accepted.
        let m = model(&two_link(SHOULDER_MAX_NM * 1.001, -3.0, 3.0, ELBOW));
        assert!(ControllerParams::design(&m, &[0.0, 0.0]).is_ok());
    }

    #[test]
    fn a_continuous_joint_gets_one_turn_of_cmac_range_around_neutral() {
        let m = model(&two_link(50.0, -3.0, 3.0, CONTINUOUS_ELBOW));
        assert_eq!(m.joints()[1].kind, JointKind::Continuous);
        let p = ControllerParams::design(&m, &[0.0, 0.7]).unwrap();
        assert_eq!(p.validate(), Ok(()));
        let axis = p.cmac.position_rad[1];
        assert_eq!((axis.low, axis.high), (0.7 - PI, 0.7 + PI));
        let env = gravity_envelope(&m, &[0.0, 0.7]).unwrap();
        assert!(env.load_nm.iter().all(|g| g.is_finite()));
        assert!((env.load_nm[1] - ELBOW_MAX_NM).abs() < 1e-6 * ELBOW_MAX_NM);
        for pose in env.pose_rad {
            assert!((pose[1] - 0.7).abs() <= PI);
        }
    }

    #[test]
    fn unusable_joints_and_poses_are_refused_by_name() {
        // A continuous joint without <limit> has neither effort nor velocity limit.
        let bare = two_link(50.0, -3.0, 3.0, BARE_CONTINUOUS_ELBOW);
        let e = ControllerParams::design(&model(&bare), &[0.0; 2]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "joint \"elbow\": effort limit = 0 is out of range: allowed finite and > 0 N·m"
        );
        let slide = two_link(50.0, -3.0, 3.0, PRISMATIC_ELBOW);
        let e = ControllerParams::design(&model(&slide), &[0.0; 2]).unwrap_err();
        assert_eq!(
            e,
            DesignError::UnsupportedJoint {
                joint: "elbow".into(),
                kind: "prismatic"
            }
        );
        let m = model(&two_link(50.0, -1.0, 1.0, ELBOW));
        let e = ControllerParams::design(&m, &[1.2, 0.0]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "joint \"shoulder\": neutral position 1.2 rad is outside its limits [-1, 1] rad"
        );
        assert!(matches!(
            gravity_envelope(&m, &[0.0, f64::NAN]),
            Err(DesignError::NeutralPose { joint, .. }) if joint == "elbow"
        ));
    }

    /// The design on Baxter's left arm (s1 at Rethink's 100 N·m, as the config sets it) keeps
    /// the gains the tables it replaces held: effective inertias at the neutral pose, rounded,
    /// [0.786, 0.864, 0.0912, 0.154, 0.0356, 0.0578, 0.034] kg·m².
    #[test]
    fn baxter_design_matches_its_former_tables_and_needs_the_s1_override() {
        let mut m = baxter_left();
        let e = ControllerParams::design(&m, &baxter_neutral_rad()).unwrap_err();
        match &e {
            DesignError::GravityExceedsEffort {
                joint,
                gravity_nm,
                effort_nm,
                ..
            } => {
                assert_eq!((joint.as_str(), *effort_nm), ("left_s1", 50.0));
                // lfd-model's `set_effort_limit` documents ~57 N·m for s1.
                assert!((gravity_nm - 57.0).abs() < 1.0, "{e}");
            }
            other => panic!("{other}"),
        }
        m.set_effort_limit("left_s1", 100.0).unwrap();
        let p = ControllerParams::design(&m, &baxter_neutral_rad()).unwrap();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(
            p.effort_limit_nm,
            [50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0]
        );
        let rounded = [0.786, 0.864, 0.0912, 0.154, 0.0356, 0.0578, 0.034];
        let half_last_digit = [5e-4, 5e-4, 5e-5, 5e-4, 5e-5, 5e-5, 5e-4];
        for j in 0..7 {
            let m_j = (p.k_p1[j] + p.k_p2[j]) / E2_BANDWIDTH_PER_S;
            assert!(
                (m_j - rounded[j]).abs() <= half_last_digit[j],
                "joint {j}: {m_j} vs {}",
                rounded[j]
            );
        }
        let axis = p.cmac.position_rad[1];
        assert_eq!((axis.low, axis.high), (-2.147, 1.047));
    }

    /// The stability argument of [`E2_BANDWIDTH_PER_S`]: on Baxter the e2 loop's modes at the
    /// neutral pose span 0.08–2.6× the design rate.
    #[test]
    fn baxter_e2_loop_modes_span_the_documented_band() {
        let m = baxter_left();
        let mass = m.mass_matrix(&SVector::from(baxter_neutral_rad()));
        let inertia = effective_inertia(&mass).unwrap();
        // M⁻¹ D is similar to D^½ M⁻¹ D^½, symmetric: real eigenvalues.
        let d_half = SMatrix::<f64, 7, 7>::from_diagonal(&SVector::from(inertia.map(f64::sqrt)));
        let modes = (d_half * mass.try_inverse().unwrap() * d_half).symmetric_eigenvalues();
        let (slow, fast) = (modes.min(), modes.max());
        assert!(
            (slow - 0.08).abs() < 0.01 && (fast - 2.6).abs() < 0.05,
            "{modes}"
        );
    }

    #[test]
    fn effective_inertia_of_coupled_and_diagonal_matrices() {
        let diag = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::<f64, 2>::new(2.0, 0.5));
        assert_eq!(effective_inertia(&diag), Some([2.0, 0.5]));
        // Coupled: 1/(M⁻¹)_00 = m00 - m01²/m11 (the Schur complement).
        let m = SMatrix::<f64, 2, 2>::new(2.0, 0.9, 0.9, 0.5);
        let e = effective_inertia(&m).unwrap();
        assert!((e[0] - (2.0 - 0.81 / 0.5)).abs() < 1e-12);
        assert!((e[1] - (0.5 - 0.81 / 2.0)).abs() < 1e-12);
        assert_eq!(effective_inertia(&SMatrix::<f64, 2, 2>::zeros()), None);
    }

    #[test]
    fn halton_coordinates_are_van_der_corput_in_prime_bases() {
        assert_eq!([0, 1, 2, 3, 6].map(nth_prime), [2, 3, 5, 7, 17]);
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(6, 2), 0.375); // 110₂ → 0.011₂
        assert!((radical_inverse(5, 3) - 7.0 / 9.0).abs() < 1e-15); // 12₃ → 0.21₃
    }
}
