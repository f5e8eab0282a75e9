//! Setpoint generators of the controller experiments (section IV-C), with a smooth ramp from
//! the arm's initial pose onto the trajectory.

use nalgebra::SVector;

/// Baxter's neutral pose (s0, s1, e0, e1, w0, w1, w2), rad; the joints that do not move hold it.
pub const NEUTRAL_POSE_RAD: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

/// Joint vector.
pub type Joints = SVector<f64, 7>;

/// Which trajectory the arm tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Experiment {
    /// The paper's test: w0 follows 0.5·sin(2πt/3) + 1.0, w1 follows 0.5·cos(2πt/3) + 0.2 (rad),
    /// the other joints hold [`NEUTRAL_POSE_RAD`].
    PaperJoints,
    /// All seven joints follow sinusoids around the neutral pose at once (see
    /// [`ALL_JOINTS_AMPLITUDE_RAD`], [`ALL_JOINTS_PERIOD_S`]): one common 6 s period, so the
    /// motion repeats as a real task would.
    AllJoints,
}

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

    /// The joints whose tracking the experiment is about (Fig. 11 shows w0 and w1).
    pub fn tracked_joints(&self) -> &'static [usize] {
        match self {
            Experiment::PaperJoints => &[4, 5],
            Experiment::AllJoints => &[0, 1, 2, 3, 4, 5, 6],
        }
    }
}

/// Amplitudes of the all-joints experiment, rad (centre: the neutral pose; all inside limits).
pub const ALL_JOINTS_AMPLITUDE_RAD: [f64; 7] = [0.3, 0.2, 0.3, 0.3, 0.5, 0.4, 0.5];
/// Periods of the all-joints experiment, s (all divide 6 s).
pub const ALL_JOINTS_PERIOD_S: [f64; 7] = [6.0, 6.0, 3.0, 6.0, 3.0, 3.0, 2.0];
/// Phases of the all-joints experiment, rad.
pub const ALL_JOINTS_PHASE_RAD: [f64; 7] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 0.5];

/// q_d, q̇_d, q̈_d at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Desired position, rad.
    pub q_rad: Joints,
    /// Desired velocity, rad/s.
    pub qdot_rad_s: Joints,
    /// Desired acceleration, rad/s².
    pub qddot_rad_s2: Joints,
}

/// The experiment's trajectory ζ(t), blended in from the initial pose q0:
/// q_d(t) = q0 + s(t)(ζ(t) - q0) with the quintic s(τ) = 10τ³ - 15τ⁴ + 6τ⁵, τ = t/T_ramp,
/// whose first two derivatives vanish at both ends. The BLF needs |e1(0)| < k_b, while the
/// paper's trajectory starts 1 rad (w0) from the neutral pose; after T_ramp, q_d = ζ exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointGenerator {
    experiment: Experiment,
    initial_rad: Joints,
    ramp_s: f64,
}

impl SetpointGenerator {
    /// A generator starting at `initial_rad` and reaching the trajectory after `ramp_s` (≥ 0).
    pub fn new(experiment: Experiment, initial_rad: Joints, ramp_s: f64) -> Self {
        Self {
            experiment,
            initial_rad,
            ramp_s: ramp_s.max(0.0),
        }
    }

    /// The trajectory ζ(t) itself and its derivatives (no ramp).
    pub fn trajectory(&self, t_s: f64) -> Setpoint {
        let mut sp = Setpoint {
            q_rad: Joints::from(NEUTRAL_POSE_RAD),
            qdot_rad_s: Joints::zeros(),
            qddot_rad_s2: Joints::zeros(),
        };
        let mut sine = |j: usize, centre: f64, amplitude: f64, period_s: f64, phase: f64| {
            let w = 2.0 * std::f64::consts::PI / period_s;
            let (s, c) = (w * t_s + phase).sin_cos();
            sp.q_rad[j] = centre + amplitude * s;
            sp.qdot_rad_s[j] = amplitude * w * c;
            sp.qddot_rad_s2[j] = -amplitude * w * w * s;
        };
        match self.experiment {
            Experiment::PaperJoints => {
                sine(4, 1.0, 0.5, 3.0, 0.0);
                // 0.5·cos(x) = 0.5·sin(x + π/2).
                sine(5, 0.2, 0.5, 3.0, std::f64::consts::FRAC_PI_2);
            }
            Experiment::AllJoints => {
                for j in 0..7 {
                    sine(
                        j,
                        NEUTRAL_POSE_RAD[j],
                        ALL_JOINTS_AMPLITUDE_RAD[j],
                        ALL_JOINTS_PERIOD_S[j],
                        ALL_JOINTS_PHASE_RAD[j],
                    );
                }
            }
        }
        sp
    }

    /// The setpoint at `t_s`: the ramp blend during the first `ramp_s`, then ζ(t).
    pub fn sample(&self, t_s: f64) -> Setpoint {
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

    fn generator(e: Experiment) -> SetpointGenerator {
        SetpointGenerator::new(e, Joints::from(NEUTRAL_POSE_RAD), 2.0)
    }

    #[test]
    fn paper_trajectory_matches_the_formula_after_the_ramp() {
        let g = generator(Experiment::PaperJoints);
        for k in 0..1000 {
            let t = 2.0 + k as f64 * 0.037;
            let sp = g.sample(t);
            let w = 2.0 * std::f64::consts::PI / 3.0;
            assert!((sp.q_rad[4] - (0.5 * (w * t).sin() + 1.0)).abs() < 1e-12);
            assert!((sp.q_rad[5] - (0.5 * (w * t).cos() + 0.2)).abs() < 1e-12);
            for j in [0, 1, 2, 3, 6] {
                assert_eq!(sp.q_rad[j], NEUTRAL_POSE_RAD[j]);
                assert_eq!(sp.qdot_rad_s[j], 0.0);
            }
        }
    }

    /// Velocities and accelerations are the derivatives of the positions (central differences),
    /// through the ramp and after it, and the blend starts at rest at the initial pose.
    #[test]
    fn derivatives_are_consistent_and_ramp_is_smooth() {
        for e in [Experiment::PaperJoints, Experiment::AllJoints] {
            let g = generator(e);
            let s0 = g.sample(0.0);
            assert_eq!(s0.q_rad, Joints::from(NEUTRAL_POSE_RAD));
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

    #[test]
    fn all_joints_stay_inside_baxter_limits() {
        let lim = lfd_control::BAXTER_LEFT_LIMITS;
        let g = generator(Experiment::AllJoints);
        for k in 0..6000 {
            let sp = g.sample(k as f64 * 0.01);
            for j in 0..7 {
                assert!(
                    sp.q_rad[j] > lim[j].lower_rad + 0.05 && sp.q_rad[j] < lim[j].upper_rad - 0.05
                );
                assert!(sp.qdot_rad_s[j].abs() < lim[j].velocity_rad_s);
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for e in [Experiment::PaperJoints, Experiment::AllJoints] {
            assert_eq!(Experiment::from_name(e.name()), Some(e));
        }
        assert_eq!(Experiment::from_name("paper"), None);
    }
}
