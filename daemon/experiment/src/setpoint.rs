//! Setpoint generators of the controller experiments (section IV-C) for an `N`-joint arm: each
//! joint follows a [`Sinusoid`] (amplitude 0 holds it), placed inside the joint's limits from
//! the arm model, with a smooth ramp from the arm's initial pose onto the trajectory.

use std::f64::consts::{FRAC_PI_2, TAU};
use std::fmt;

use lfd_model::ArmModel;
use nalgebra::SVector;

/// Joint vector.
pub type Joints<const N: usize> = SVector<f64, N>;

/// Which trajectory the arm tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// The paper's test on Baxter: w0 (joint 4) follows 0.5·sin(2πt/3) + 1.0, w1 (joint 5)
    /// follows 0.5·cos(2πt/3) + 0.2 (rad), the other joints hold the neutral pose. Needs an
    /// arm with at least 6 joints whose limits contain those ranges.
    PaperJoints,
    /// Every joint follows a sinusoid around the neutral pose at once, sized from the joint's
    /// limits (see [`Experiment::trajectory`]); one common 6 s period, so the motion repeats as
    /// a real task would.
    AllJoints,
}

/// The paper's joints w0 and w1 (Fig. 11), by chain index.
pub const PAPER_JOINTS: [usize; 2] = [4, 5];

/// Largest amplitude of the all-joints experiment per chain position, rad, before the joint's
/// limits shrink it: the joints nearer the root move more of the arm and swing less.
pub const ALL_JOINTS_AMPLITUDE_RAD: [f64; 7] = [0.3, 0.2, 0.3, 0.3, 0.5, 0.4, 0.5];
/// Periods of the all-joints experiment per chain position, s (all divide 6 s).
pub const ALL_JOINTS_PERIOD_S: [f64; 7] = [6.0, 6.0, 3.0, 6.0, 3.0, 3.0, 2.0];
/// Phases of the all-joints experiment per chain position, rad.
pub const ALL_JOINTS_PHASE_RAD: [f64; 7] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 0.5];
/// Distance every generated position keeps from the joint's limits, rad: the arm lags the
/// setpoint by up to the tracking error and must not reach the plant's end stops.
pub const LIMIT_MARGIN_RAD: f64 = 0.1;
/// The all-joints sweep uses at most this fraction of a joint's range.
pub const ALL_JOINTS_RANGE_FRACTION: f64 = 0.5;
/// The all-joints peak velocity stays below this fraction of the joint's velocity limit.
pub const ALL_JOINTS_VELOCITY_FRACTION: f64 = 0.5;

impl Experiment {
    /// The command-line name (`paper-joints`, `all-joints`).
    pub fn name(&self) -> &'static str {
        match self {
            Experiment::PaperJoints => "paper-joints",
            Experiment::AllJoints => "all-joints",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper-joints" => Some(Experiment::PaperJoints),
            "all-joints" => Some(Experiment::AllJoints),
            _ => None,
        }
    }

    /// The joints whose tracking the experiment is about on an arm of `joint_count` joints
    /// (Fig. 11 shows w0 and w1).
    pub fn tracked_joints(&self, joint_count: usize) -> Vec<usize> {
        match self {
            Experiment::PaperJoints => PAPER_JOINTS
                .into_iter()
                .filter(|&j| j < joint_count)
                .collect(),
            Experiment::AllJoints => (0..joint_count).collect(),
        }
    }

    /// The experiment's trajectory on `model` around `neutral_rad` (the pose the joints that
    /// do not move hold). Refused when a sinusoid would leave the joint's limits (less
    /// [`LIMIT_MARGIN_RAD`]) or, for [`Experiment::PaperJoints`], the arm has fewer than 6
    /// joints.
    pub fn trajectory<const N: usize>(
        &self,
        model: &ArmModel<N>,
        neutral_rad: &[f64; N],
    ) -> Result<Trajectory<N>, TrajectoryError> {
        let trajectory = match self {
            Experiment::PaperJoints => paper_joints(neutral_rad)?,
            Experiment::AllJoints => all_joints(model, neutral_rad),
        };
        trajectory.check_limits(model, *self)?;
        Ok(trajectory)
    }
}

fn paper_joints<const N: usize>(neutral_rad: &[f64; N]) -> Result<Trajectory<N>, TrajectoryError> {
    if N <= PAPER_JOINTS[1] {
        return Err(TrajectoryError::TooFewJoints {
            experiment: Experiment::PaperJoints,
            joints: N,
            needed: PAPER_JOINTS[1] + 1,
        });
    }
    let mut t = Trajectory::hold(neutral_rad);
    t.joints[PAPER_JOINTS[0]] = Sinusoid {
        centre_rad: 1.0,
        amplitude_rad: 0.5,
        period_s: 3.0,
        phase_rad: 0.0,
    };
    // 0.5·cos(x) = 0.5·sin(x + π/2).
    t.joints[PAPER_JOINTS[1]] = Sinusoid {
        centre_rad: 0.2,
        amplitude_rad: 0.5,
        period_s: 3.0,
        phase_rad: FRAC_PI_2,
    };
    Ok(t)
}

/// Each joint's sinusoid from its limits: the chain position's amplitude, shrunk to use at
/// most [`ALL_JOINTS_RANGE_FRACTION`] of the range and [`ALL_JOINTS_VELOCITY_FRACTION`] of the
/// velocity limit; centred on the neutral pose, moved inwards just enough to keep
/// [`LIMIT_MARGIN_RAD`] from both limits. Peak accelerations stay those of the nominal
/// amplitudes (≤ 4.9 rad/s², inside the CMAC's default ±10 rad/s² axis), as amplitudes only
/// shrink.
fn all_joints<const N: usize>(model: &ArmModel<N>, neutral_rad: &[f64; N]) -> Trajectory<N> {
    let joints = model.joints();
    Trajectory {
        joints: std::array::from_fn(|j| {
            let pattern = j.min(ALL_JOINTS_AMPLITUDE_RAD.len() - 1);
            let period_s = ALL_JOINTS_PERIOD_S[pattern];
            let (lower, upper) = (joints[j].lower_rad, joints[j].upper_rad);
            // A continuous joint's infinite range caps nothing.
            let range_cap = ALL_JOINTS_RANGE_FRACTION * 0.5 * (upper - lower);
            let velocity_cap =
                ALL_JOINTS_VELOCITY_FRACTION * joints[j].velocity_rad_s * period_s / TAU;
            let amplitude = ALL_JOINTS_AMPLITUDE_RAD[pattern]
                .min(range_cap)
                .min(velocity_cap)
                .max(0.0);
            let (lo, hi) = (
                lower + LIMIT_MARGIN_RAD + amplitude,
                upper - LIMIT_MARGIN_RAD - amplitude,
            );
            let (centre_rad, amplitude_rad) = if lo <= hi {
                (neutral_rad[j].max(lo).min(hi), amplitude)
            } else {
                // A range narrower than twice the margin: hold its middle.
                (0.5 * (lower + upper), 0.0)
            };
            Sinusoid {
                centre_rad,
                amplitude_rad,
                period_s,
                phase_rad: ALL_JOINTS_PHASE_RAD[pattern],
            }
        }),
    }
}

/// One joint's q_d(t) = centre + amplitude·sin(2πt/period + phase).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sinusoid {
    /// Centre, rad.
    pub centre_rad: f64,
    /// Amplitude, rad (0: the joint holds its centre).
    pub amplitude_rad: f64,
    /// Period, s (> 0).
    pub period_s: f64,
    /// Phase at t = 0, rad.
    pub phase_rad: f64,
}

impl Sinusoid {
    /// Holding `q_rad`.
    pub fn hold(q_rad: f64) -> Self {
        Self {
            centre_rad: q_rad,
            amplitude_rad: 0.0,
            period_s: 1.0,
            phase_rad: 0.0,
        }
    }

    /// The lowest and highest position, rad.
    pub fn range_rad(&self) -> (f64, f64) {
        let a = self.amplitude_rad.abs();
        (self.centre_rad - a, self.centre_rad + a)
    }

    /// Position, velocity and acceleration at `t_s`.
    fn at(&self, t_s: f64) -> (f64, f64, f64) {
        let w = TAU / self.period_s;
        let (s, c) = (w * t_s + self.phase_rad).sin_cos();
        let a = self.amplitude_rad;
        (self.centre_rad + a * s, a * w * c, -a * w * w * s)
    }
}

/// The experiment's trajectory ζ(t): one sinusoid per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory<const N: usize> {
    /// Per joint, in chain order.
    pub joints: [Sinusoid; N],
}

impl<const N: usize> Trajectory<N> {
    /// Every joint holding `q_rad`.
    pub fn hold(q_rad: &[f64; N]) -> Self {
        Self {
            joints: q_rad.map(Sinusoid::hold),
        }
    }

    /// ζ(t) and its derivatives.
    pub fn sample(&self, t_s: f64) -> Setpoint<N> {
        let mut sp = Setpoint {
            q_rad: Joints::zeros(),
            qdot_rad_s: Joints::zeros(),
            qddot_rad_s2: Joints::zeros(),
        };
        for (j, s) in self.joints.iter().enumerate() {
            (sp.q_rad[j], sp.qdot_rad_s[j], sp.qddot_rad_s2[j]) = s.at(t_s);
        }
        sp
    }

    /// Every sinusoid inside its joint's limits less [`LIMIT_MARGIN_RAD`].
    fn check_limits(
        &self,
        model: &ArmModel<N>,
        experiment: Experiment,
    ) -> Result<(), TrajectoryError> {
        for (s, info) in self.joints.iter().zip(model.joints()) {
            let (low, high) = s.range_rad();
            if !(low >= info.lower_rad + LIMIT_MARGIN_RAD
                && high <= info.upper_rad - LIMIT_MARGIN_RAD)
            {
                return Err(TrajectoryError::OutsideLimits {
                    experiment,
                    joint: info.name.clone(),
                    range_rad: (low, high),
                    limits_rad: (info.lower_rad, info.upper_rad),
                });
            }
        }
        Ok(())
    }
}

/// Why an experiment has no trajectory on an arm.
#[derive(Debug, Clone, PartialEq)]
pub enum TrajectoryError {
    /// The experiment moves a joint the arm does not have.
    TooFewJoints {
        /// The experiment.
        experiment: Experiment,
        /// The arm's joints.
        joints: usize,
        /// The joints it needs.
        needed: usize,
    },
    /// A sinusoid leaves its joint's limits (less the margin).
    OutsideLimits {
        /// The experiment.
        experiment: Experiment,
        /// The joint's URDF name.
        joint: String,
        /// The sinusoid's lowest and highest position, rad.
        range_rad: (f64, f64),
        /// The joint's limits, rad.
        limits_rad: (f64, f64),
    },
}

impl fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrajectoryError::TooFewJoints {
                experiment,
                joints,
                needed,
            } => write!(
                f,
                "experiment {} moves joints {PAPER_JOINTS:?} (Baxter's w0, w1) and needs an arm of \
                 at least {needed} joints; this arm has {joints} (all-joints runs on any arm)",
                experiment.name()
            ),
            TrajectoryError::OutsideLimits {
                experiment,
                joint,
                range_rad,
                limits_rad,
            } => write!(
                f,
                "experiment {}: joint {joint} would move over [{:.4}, {:.4}] rad, outside its \
                 limits [{:.4}, {:.4}] rad less {LIMIT_MARGIN_RAD} rad (all-joints sizes its \
                 motion from the limits of any arm)",
                experiment.name(),
                range_rad.0,
                range_rad.1,
                limits_rad.0,
                limits_rad.1
            ),
        }
    }
}

impl std::error::Error for TrajectoryError {}

/// q_d, q̇_d, q̈_d at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint<const N: usize> {
    /// Desired position, rad.
    pub q_rad: Joints<N>,
    /// Desired velocity, rad/s.
    pub qdot_rad_s: Joints<N>,
    /// Desired acceleration, rad/s².
    pub qddot_rad_s2: Joints<N>,
}

/// The trajectory ζ(t), blended in from the initial pose q0:
/// q_d(t) = q0 + s(t)(ζ(t) - q0) with the quintic s(τ) = 10τ³ - 15τ⁴ + 6τ⁵, τ = t/T_ramp,
/// whose first two derivatives vanish at both ends. The BLF needs |e1(0)| < k_b, while the
/// paper's trajectory starts 1 rad (w0) from the neutral pose; after T_ramp, q_d = ζ exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointGenerator<const N: usize> {
    trajectory: Trajectory<N>,
    initial_rad: Joints<N>,
    ramp_s: f64,
}

impl<const N: usize> SetpointGenerator<N> {
    /// A generator starting at `initial_rad` and reaching `trajectory` after `ramp_s` (≥ 0).
    pub fn new(trajectory: Trajectory<N>, initial_rad: Joints<N>, ramp_s: f64) -> Self {
        Self {
            trajectory,
            initial_rad,
            ramp_s: ramp_s.max(0.0),
        }
    }

    /// The trajectory ζ(t) itself and its derivatives (no ramp).
    pub fn trajectory(&self, t_s: f64) -> Setpoint<N> {
        self.trajectory.sample(t_s)
    }

    /// The setpoint at `t_s`: the ramp blend during the first `ramp_s`, then ζ(t).
    pub fn sample(&self, t_s: f64) -> Setpoint<N> {
        let z = self.trajectory(t_s);
        if t_s >= self.ramp_s {
            return z;
        }
        let tau = (t_s / self.ramp_s).max(0.0);
        let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
        let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / self.ramp_s;
        let dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau * tau) / (self.ramp_s * self.ramp_s);
        let gap = z.q_rad - self.initial_rad;
        Setpoint {
            q_rad: self.initial_rad + gap * s,
            qdot_rad_s: gap * ds + z.qdot_rad_s * s,
            qddot_rad_s2: gap * dds + z.qdot_rad_s * (2.0 * ds) + z.qddot_rad_s2 * s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_config::{Config, PRESETS, for_joint_count};
    use lfd_model::RobotSection;

    /// Baxter's neutral pose (the baxter-left preset's).
    const BAXTER_NEUTRAL_RAD: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

    fn baxter() -> (ArmModel<7>, [f64; 7]) {
        let config = Config::load_for(None, Some("baxter-left")).unwrap();
        let model = config.robot.load_model::<7>(&config.source).unwrap();
        let neutral = config.robot.neutral_for(&model, &config.source).unwrap();
        (model, neutral)
    }

    fn generator(e: Experiment) -> SetpointGenerator<7> {
        let (model, neutral) = baxter();
        let t = e.trajectory(&model, &neutral).unwrap();
        SetpointGenerator::new(t, Joints::from(neutral), 2.0)
    }

    #[test]
    fn paper_trajectory_matches_the_formula_after_the_ramp() {
        let g = generator(Experiment::PaperJoints);
        for k in 0..1000 {
            let t = 2.0 + k as f64 * 0.037;
            let sp = g.sample(t);
            let w = TAU / 3.0;
            assert!((sp.q_rad[4] - (0.5 * (w * t).sin() + 1.0)).abs() < 1e-12);
            assert!((sp.q_rad[5] - (0.5 * (w * t).cos() + 0.2)).abs() < 1e-12);
            for j in [0, 1, 2, 3, 6] {
                assert_eq!(sp.q_rad[j], BAXTER_NEUTRAL_RAD[j]);
                assert_eq!(sp.qdot_rad_s[j], 0.0);
            }
        }
    }

    /// The limits leave Baxter's tuned all-joints motion as it was: every amplitude the chain
    /// position's, every centre the neutral pose.
    #[test]
    fn baxter_all_joints_is_the_tuned_trajectory() {
        let (model, neutral) = baxter();
        let t = Experiment::AllJoints.trajectory(&model, &neutral).unwrap();
        for (j, s) in t.joints.iter().enumerate() {
            assert_eq!(s.amplitude_rad, ALL_JOINTS_AMPLITUDE_RAD[j], "joint {j}");
            assert_eq!(s.centre_rad, BAXTER_NEUTRAL_RAD[j], "joint {j}");
            assert_eq!(s.period_s, ALL_JOINTS_PERIOD_S[j]);
        }
    }

    /// Velocities and accelerations are the derivatives of the positions (central differences),
    /// through the ramp and after it, and the blend starts at rest at the initial pose.
    #[test]
    fn derivatives_are_consistent_and_ramp_is_smooth() {
        for e in [Experiment::PaperJoints, Experiment::AllJoints] {
            let g = generator(e);
            let s0 = g.sample(0.0);
            assert_eq!(s0.q_rad, Joints::from(BAXTER_NEUTRAL_RAD));
            assert!(s0.qdot_rad_s.norm() < 1e-12);
            let h = 1e-5;
            // Off the ramp's end point, where the jerk (not checked) jumps.
            for k in 1..600 {
                let t = k as f64 * 0.01 + 0.003;
                let (a, b, c) = (g.sample(t - h), g.sample(t), g.sample(t + h));
                let v = (c.q_rad - a.q_rad) / (2.0 * h);
                let acc = (c.qdot_rad_s - a.qdot_rad_s) / (2.0 * h);
                assert!((v - b.qdot_rad_s).norm() < 1e-6, "{e:?} t={t}");
                assert!((acc - b.qddot_rad_s2).norm() < 1e-5, "{e:?} t={t}");
            }
        }
    }

    /// On every preset, each joint's all-joints sinusoid (ramp included) stays 0.05 rad inside
    /// the model's limits and below the velocity limit.
    fn stays_inside_limits<const N: usize>(config: &Config) -> Result<(), String> {
        let model = config.robot.load_model::<N>(&config.source).unwrap();
        let neutral = config.robot.neutral_for(&model, &config.source).unwrap();
        let t = Experiment::AllJoints.trajectory(&model, &neutral).unwrap();
        let g = SetpointGenerator::new(t, Joints::from(neutral), 2.0);
        for k in 0..6000 {
            let sp = g.sample(k as f64 * 0.01);
            for (j, info) in model.joints().iter().enumerate() {
                let q = sp.q_rad[j];
                assert!(
                    q > info.lower_rad + 0.05 && q < info.upper_rad - 0.05,
                    "{}: {q} rad",
                    info.name
                );
                assert!(
                    sp.qdot_rad_s[j].abs() < info.velocity_rad_s,
                    "{}",
                    info.name
                );
            }
        }
        Ok(())
    }

    #[test]
    fn all_joints_stay_inside_every_presets_limits() {
        for preset in &PRESETS {
            let config = Config::load_for(None, Some(preset.name)).unwrap();
            let n = config.robot.joint_count();
            for_joint_count!(n, stays_inside_limits(&config), format!("{n} joints")).unwrap();
        }
    }

    #[test]
    fn paper_joints_is_refused_where_it_does_not_fit() {
        let config = Config::load_for(None, Some("panda")).unwrap();
        let model = config.robot.load_model::<7>(&config.source).unwrap();
        let neutral = config.robot.neutral_for(&model, &config.source).unwrap();
        let e = Experiment::PaperJoints
            .trajectory(&model, &neutral)
            .unwrap_err();
        assert!(
            matches!(&e, TrajectoryError::OutsideLimits { joint, .. } if joint == "panda_joint6"),
            "{e}"
        );
        let short = paper_joints(&[0.0; 5]).unwrap_err();
        assert!(short.to_string().contains("at least 6 joints"), "{short}");
    }

    #[test]
    fn names_round_trip() {
        for e in [Experiment::PaperJoints, Experiment::AllJoints] {
            assert_eq!(Experiment::from_name(e.name()), Some(e));
        }
        assert_eq!(Experiment::from_name("paper"), None);
        assert_eq!(Experiment::PaperJoints.tracked_joints(7), vec![4, 5]);
        assert_eq!(
            Experiment::AllJoints.tracked_joints(6),
            (0..6).collect::<Vec<_>>()
        );
    }
}
